"""Second-order structural models ``M q'' + D q' + K q = F u`` and their state space.

Stiffness and damping are kept as sums of named per-connection terms so that a
study can vary one interface (``K(p) = K_rest + p * K_unit``) without rebuilding
the assembly. :meth:`SecondOrderModel.to_statespace` gives a
``control.StateSpace`` with named states ``<coord>`` and ``<coord>_dot``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import control
import numpy as np
import pandas as pd
import scipy.linalg


@dataclass(frozen=True)
class SecondOrderModel:
    """Linear structural model in independent coordinates (SI units throughout).

    ``M q'' + D q' + K q = F u`` with ``K = sum(K_terms)`` and ``D = sum(D_terms)``.

    Attributes
    ----------
    name : str
        Model name.
    coords : tuple of str
        Names of the independent coordinates (m or rad).
    M : numpy.ndarray
        Mass matrix (kg, kg*m^2), symmetric positive definite.
    K_terms : dict of str to numpy.ndarray
        Per-connection stiffness matrices (N/m, N*m/rad).
    D_terms : dict of str to numpy.ndarray
        Per-connection damping matrices (N*s/m, N*m*s/rad).
    F : numpy.ndarray
        Input map, generalised force per unit input (``n x m``).
    inputs : tuple of str
        Input names (N or N*m).
    Cq : numpy.ndarray
        Displacement-type output map ``y = Cq q`` (m or rad).
    q_outputs : tuple of str
        Names of those outputs.
    Cv : numpy.ndarray
        Rate-type output map ``y = Cv q'`` (m/s or rad/s).
    v_outputs : tuple of str
        Names of those outputs.
    body_of_coord : tuple of str
        For each full coordinate, the body it belongs to.
    N : numpy.ndarray
        Map from independent to full coordinates (``q_full = N q``).
    M_full : numpy.ndarray
        Block-diagonal mass matrix of the full coordinates (kg, kg*m^2).
    n_rigid : int, optional
        Number of zero-frequency (free) modes of the structure.
    """

    name: str
    coords: tuple[str, ...]
    M: np.ndarray
    K_terms: dict[str, np.ndarray]
    D_terms: dict[str, np.ndarray]
    F: np.ndarray
    inputs: tuple[str, ...]
    Cq: np.ndarray
    q_outputs: tuple[str, ...]
    Cv: np.ndarray
    v_outputs: tuple[str, ...]
    body_of_coord: tuple[str, ...] = field(repr=False)
    N: np.ndarray = field(repr=False)
    M_full: np.ndarray = field(repr=False)
    n_rigid: int = 0

    @property
    def K(self) -> np.ndarray:
        """Total stiffness matrix (sum of the connection terms)."""
        return _sum_terms(self.K_terms, len(self.coords))

    @property
    def D(self) -> np.ndarray:
        """Total damping matrix (sum of the connection terms)."""
        return _sum_terms(self.D_terms, len(self.coords))

    @property
    def outputs(self) -> tuple[str, ...]:
        """All output names: displacement-type, then rate-type."""
        return self.q_outputs + self.v_outputs

    @property
    def states(self) -> tuple[str, ...]:
        """State names of the first-order form: the coordinates, then ``<coord>_dot``."""
        return self.coords + tuple(f"{c}_dot" for c in self.coords)

    def _check_connection(self, term: str) -> None:
        """Raise KeyError, naming the connections there are, if ``term`` is not one."""
        if term not in self.K_terms:
            raise KeyError(f"no connection '{term}' in {self.name}; have {sorted(self.K_terms)}")

    def scaled(self, term: str, factor: float, damping_factor: float | None = None):
        """Return a copy with connection ``term`` stiffness scaled by ``factor``.

        Parameters
        ----------
        term : str
            Connection name, a key of ``K_terms``.
        factor : float
            Stiffness factor (dimensionless).
        damping_factor : float, optional
            Factor on the damping of the same term (default ``sqrt(factor)``, which keeps
            the damping ratio of that connection).

        Returns
        -------
        SecondOrderModel
            The modified copy.

        Raises
        ------
        KeyError
            If there is no connection ``term``.
        """
        self._check_connection(term)
        dfac = np.sqrt(factor) if damping_factor is None else damping_factor
        K_terms = {**self.K_terms, term: self.K_terms[term] * factor}
        D_terms = dict(self.D_terms)
        if term in D_terms:
            D_terms[term] = D_terms[term] * dfac
        return replace(self, K_terms=K_terms, D_terms=D_terms)

    def state_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(A, B, C)`` of the first-order form with state ``[q, q']``.

        Returns
        -------
        tuple of numpy.ndarray
            ``A`` (2n x 2n, 1/s), ``B`` (2n x m), ``C`` (p x 2n); outputs as :attr:`outputs`.
        """
        n = len(self.coords)
        Minv = np.linalg.inv(self.M)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ self.K, -Minv @ self.D]])
        B = np.vstack([np.zeros_like(self.F), Minv @ self.F])
        C = np.vstack([np.hstack([self.Cq, np.zeros_like(self.Cq)]),
                       np.hstack([np.zeros_like(self.Cv), self.Cv])])
        return A, B, C

    def connection_matrices(self, term: str) -> tuple[np.ndarray, np.ndarray]:
        """State-matrix parts of connection ``term``, in the layout of :meth:`state_matrices`.

        ``A`` of the model with that connection's stiffness scaled by ``k`` and its
        damping by ``d`` is ``A`` without it plus ``k A_K + d A_D``.

        Parameters
        ----------
        term : str
            Connection name, a key of ``K_terms``.

        Returns
        -------
        A_K, A_D : numpy.ndarray
            ``-M^-1 K_term`` in the lower left and ``-M^-1 D_term`` (zero without
            damping) in the lower right block of a 2n x 2n matrix (1/s^2 and 1/s per unit
            factor).

        Raises
        ------
        KeyError
            If there is no connection ``term``.
        """
        self._check_connection(term)
        n = len(self.coords)
        Minv = np.linalg.inv(self.M)
        A_K, A_D = np.zeros((2 * n, 2 * n)), np.zeros((2 * n, 2 * n))
        A_K[n:, :n] = -Minv @ self.K_terms[term]
        if term in self.D_terms:
            A_D[n:, n:] = -Minv @ self.D_terms[term]
        return A_K, A_D

    def to_statespace(self) -> control.StateSpace:
        """The model as a ``control.StateSpace`` with named states, inputs and outputs.

        Returns
        -------
        control.StateSpace
            States :attr:`states`, inputs :attr:`inputs` (N, N*m), outputs :attr:`outputs`
            (m, rad, m/s, rad/s); no feedthrough.
        """
        A, B, C = self.state_matrices()
        D = np.zeros((C.shape[0], B.shape[1]))
        return control.ss(A, B, C, D, name=self.name, states=list(self.states),
                          inputs=list(self.inputs), outputs=list(self.outputs))

    def energy_by_body(self, q: np.ndarray) -> dict[str, float]:
        """Kinetic-energy-like share of each body for a (complex) coordinate vector ``q``.

        Parameters
        ----------
        q : numpy.ndarray
            Independent-coordinate vector (m, rad), e.g. a mode shape.

        Returns
        -------
        dict of str to float
            ``Re(conj(q_full_i) (M_full q_full)_i)`` summed over each body's coordinates
            (kg*m^2 per unit amplitude squared).
        """
        qf = self.N @ q
        out: dict[str, float] = {}
        for i, body in enumerate(self.body_of_coord):
            out.setdefault(body, 0.0)
            row = self.M_full[i]
            out[body] += float(np.real(np.conj(qf[i]) * (row @ qf)))
        return out

    def mode_table(self) -> pd.DataFrame:
        """Open-loop modes: frequency, damping ratio and the dominant body.

        The ``n_rigid`` free modes come first (frequency 0, shapes from the null space
        of ``K``), then one row per complex pair or real eigenvalue of the state
        matrix, sorted by frequency. The dominant body carries the largest share of the
        mode's kinetic energy (of its displacement for free modes).

        Returns
        -------
        pandas.DataFrame
            Columns ``freq_hz`` (Hz), ``damping`` (ratio), ``dominant`` (body name,
            ``free (<body>)`` for free modes), ``share`` (its energy fraction), ``re`` and
            ``im`` (real part and modulus of the imaginary part of the eigenvalue, 1/s).
        """
        rows = []
        if self.n_rigid:
            _, shapes = scipy.linalg.eigh(self.K, self.M)
            for k in range(self.n_rigid):
                rows.append(self._mode_row(0.0, shapes[:, k], rigid=True))
        A, _, _ = self.state_matrices()
        lam, vecs = np.linalg.eig(A)
        n = len(self.coords)
        order = np.argsort(np.abs(lam), kind="stable")[2 * self.n_rigid:]
        for k in order:
            if lam[k].imag < 0:
                continue
            rows.append(self._mode_row(lam[k], vecs[n:, k], rigid=False))
        return pd.DataFrame(rows).sort_values(["freq_hz", "re"], kind="stable").reset_index(
            drop=True)

    def _mode_row(self, s: complex, shape: np.ndarray, rigid: bool) -> dict:
        energy = self.energy_by_body(shape)
        total = sum(abs(v) for v in energy.values()) or 1.0
        dominant = max(energy, key=lambda b: abs(energy[b]))
        wn = abs(s)
        return {
            "freq_hz": wn / (2 * np.pi),
            "damping": float(-np.real(s) / wn) if wn > 0 else 0.0,
            "dominant": f"free ({dominant})" if rigid else dominant,
            "share": abs(energy[dominant]) / total,
            "re": float(np.real(s)), "im": float(abs(np.imag(s))),
        }


def _sum_terms(terms: dict[str, np.ndarray], n: int) -> np.ndarray:
    total = np.zeros((n, n))
    for mat in terms.values():
        total = total + mat
    return total
