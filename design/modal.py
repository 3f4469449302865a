"""Modal summaries: damping tables and closed-loop bandwidth.

* :func:`damping_table` lists every eigenvalue (one row per complex pair) with
  its natural frequency, damping ratio, time constant and, when state names
  are known, the state that participates most in it.
* :func:`closed_loop_bandwidth` is the frequency where a SISO closed-loop
  transfer first falls 3 dB below its DC gain.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pandas as pd
import scipy.linalg
import scipy.optimize

from arcsec.design.freqresp import SisoResponse
from arcsec.design.lti import flexible_eigenvalues


def damping_table(A, *, n_rigid: int = 0, names=None) -> pd.DataFrame:
    """Eigenvalues of ``A`` (matrix or control.StateSpace) as a table sorted by frequency.

    Complex pairs give one row (the ``Im > 0`` member).

    Parameters
    ----------
    A : array_like or control.StateSpace
        State matrix (1/s), or a system whose ``A`` is used.
    n_rigid : int, optional
        Number of eigenvalues nearest the origin (rigid modes) to drop.
    names : sequence of str, optional
        State names for ``dominant_state`` (default: the StateSpace state names).

    Returns
    -------
    pandas.DataFrame
        Columns ``eigenvalue`` (1/s), ``freq_hz`` (undamped natural frequency
        |λ|/2π, Hz), ``damped_freq_hz`` (|Im λ|/2π, Hz), ``damping_ratio``
        (-Re λ/|λ|, NaN at the origin), ``time_constant_s`` (-1/Re λ, s; negative for
        growing modes, inf on the axis) and, when names are known, ``dominant_state``,
        the state with the largest participation factor |v_i w_i| (right and left
        eigenvectors, independent of state scaling).

    Raises
    ------
    ValueError
        If ``names`` has the wrong length (the rigid-eigenvalue check in
        :func:`design.lti.flexible_eigenvalues` raises too when the dropped
        eigenvalues are not near the origin).
    """
    if isinstance(A, control.StateSpace):
        names = list(A.state_labels) if names is None else names
        A = A.A
    A = np.asarray(A, dtype=float)
    if names is not None and len(names) != A.shape[0]:
        raise ValueError(f"{len(names)} names for {A.shape[0]} states")
    lam, left, right = scipy.linalg.eig(A, left=True, right=True)
    flexible_eigenvalues(lam, n_rigid, A)  # raises when the rigid eigenvalues are not rigid
    keep = np.sort(np.argsort(np.abs(lam), kind="stable")[max(n_rigid, 0):])
    keep = keep[lam[keep].imag >= 0]
    lam_k = lam[keep]
    modulus = np.abs(lam_k)
    with np.errstate(divide="ignore", invalid="ignore"):
        table = pd.DataFrame({
            "eigenvalue": lam_k,
            "freq_hz": modulus / (2 * np.pi),
            "damped_freq_hz": np.abs(lam_k.imag) / (2 * np.pi),
            "damping_ratio": np.where(modulus > 0, -lam_k.real / modulus, np.nan),
            "time_constant_s": -1.0 / lam_k.real,
        })
    if names is not None:
        participation = np.abs(left[:, keep].conj() * right[:, keep])
        table["dominant_state"] = [names[i] for i in np.argmax(participation, axis=0)]
    return table.sort_values("freq_hz", kind="stable").reset_index(drop=True)


def closed_loop_bandwidth(T, *, drop_db: float = 3.0, omega=None) -> float:
    """Bandwidth of a SISO closed-loop transfer ``T``: the first frequency where
    ``|T(jω)|`` falls ``drop_db`` dB below ``|T(0)|``.

    The crossing is located on the grid and refined by Brent's method to 1e-12 relative.

    Parameters
    ----------
    T : control.StateSpace or tuple
        SISO closed-loop transfer, or ``(A, B, C, D)``.
    drop_db : float, optional
        Drop below the DC gain that defines the bandwidth, dB.
    omega : array_like, optional
        Search grid, rad/s (default: the clustered grid of :meth:`SisoResponse.default_grid`).

    Returns
    -------
    float
        Bandwidth, Hz; inf when ``|T|`` never falls that far on the grid.

    Raises
    ------
    ValueError
        If ``T`` has a pole at the origin or zero DC gain, or ``|T|`` is already below
        the level at the lowest grid frequency.
    """
    resp = SisoResponse(T)
    if resp.pole_at_origin:
        raise ValueError("T has a pole at the origin: no DC gain to measure a bandwidth from")
    dc = abs(resp.at(0.0))
    if dc == 0:
        raise ValueError("T has zero DC gain: a -dB bandwidth from DC is undefined")
    level = dc * 10 ** (-drop_db / 20)
    grid = resp.default_grid() if omega is None else np.unique(np.asarray(omega, dtype=float))
    below = np.flatnonzero(np.abs(resp(grid)) < level)
    if below.size == 0:
        return math.inf
    i = below[0]
    if i == 0:
        raise ValueError(f"|T| is already {drop_db} dB below DC at the lowest grid frequency")
    w = scipy.optimize.brentq(lambda x: abs(resp.at(x)) - level, grid[i - 1], grid[i],
                              xtol=np.finfo(float).tiny, rtol=1e-12)
    return w / (2 * np.pi)
