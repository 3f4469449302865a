"""Rigid body plus lightly damped flexible modes in second-order modal form.

The plant is a single-axis pointing body of inertia ``J`` (kg·m²) driven by a
collocated torque actuator. Mode ``k`` has natural frequency ``f_k`` (Hz),
damping ratio ``zeta_k`` and a dimensionless participation factor ``phi_k``:

    J theta''                      = T
    q_k'' + 2 zeta_k w_k q_k' + w_k² q_k = phi_k T / J
    angle = theta + sum_k phi_k q_k,   rate = angle'

so each mode adds ``phi_k² / (J (s² + 2 zeta_k w_k s + w_k²))`` to the
torque-to-angle transfer (w_k = 2 pi f_k in rad/s). Collocation makes the
torque-to-angle transfer alternate poles and zeros along the jω-axis.
"""

from __future__ import annotations

import control
import numpy as np


def flexible_modal_plant(inertia_kgm2: float, freqs_hz, zetas, modal_gains, *,
                         name: str = "flexible_plant") -> control.StateSpace:
    """Return the rigid body + N mode state-space model described in the module docstring.

    Parameters
    ----------
    inertia_kgm2 : float
        Rigid-body inertia J about the pointing axis, kg*m^2 (> 0).
    freqs_hz : array_like
        Natural frequencies of the N flexible modes, Hz (> 0).
    zetas : float or array_like
        Damping ratios of the modes (dimensionless, >= 0); a scalar applies to all.
    modal_gains : float or array_like
        Participation factors phi_k (dimensionless); a scalar applies to all.
    name : str, optional
        System name.

    Returns
    -------
    control.StateSpace
        2 + 2N states ``theta`` (rad), ``omega`` (rad/s), ``q{k}`` (rad),
        ``q{k}_dot`` (rad/s); input ``torque`` (N*m); outputs ``angle`` (rad) and
        ``rate`` (rad/s).

    Raises
    ------
    ValueError
        If the inertia or a mode frequency is not positive, or a damping ratio is negative.
    """
    if not inertia_kgm2 > 0:
        raise ValueError(f"inertia_kgm2 must be positive, got {inertia_kgm2}")
    freqs = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    n_modes = freqs.size
    zetas = np.broadcast_to(np.asarray(zetas, dtype=float), (n_modes,))
    phis = np.broadcast_to(np.asarray(modal_gains, dtype=float), (n_modes,))
    if np.any(freqs <= 0) or np.any(zetas < 0):
        raise ValueError("mode frequencies must be positive and damping ratios non-negative")
    w = 2 * np.pi * freqs
    n = 2 + 2 * n_modes
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((2, n))
    A[0, 1] = 1.0
    B[1, 0] = 1.0 / inertia_kgm2
    C[0, 0] = C[1, 1] = 1.0
    for k in range(n_modes):
        i = 2 + 2 * k
        A[i, i + 1] = 1.0
        A[i + 1, i] = -w[k] ** 2
        A[i + 1, i + 1] = -2 * zetas[k] * w[k]
        B[i + 1, 0] = phis[k] / inertia_kgm2
        C[0, i] = C[1, i + 1] = phis[k]
    states = ["theta", "omega"] + [s for k in range(1, n_modes + 1) for s in (f"q{k}", f"q{k}_dot")]
    return control.ss(A, B, C, np.zeros((2, 1)), inputs=["torque"], outputs=["angle", "rate"],
                      states=states, name=name)


def benchmark_plant(n_modes: int, *, inertia_kgm2: float = 100.0, first_mode_hz: float = 5.0,
                    zeta: float = 0.005, seed: int = 0) -> control.StateSpace:
    """The test/benchmark family: J = 100 kg*m^2 plus ``n_modes`` modes with zeta = 0.005.

    Mode k (k = 0..N-1) sits at ``first_mode_hz * (1 + k**1.3)`` Hz with a
    participation factor drawn uniformly from [0.15, 0.3] by a seeded generator,
    so the model is deterministic. 29 modes give 60 states and 99 modes 200 states
    (the models of the reference benchmark, anchors §1.4).

    Parameters
    ----------
    n_modes : int
        Number of flexible modes N.
    inertia_kgm2 : float, optional
        Rigid-body inertia, kg*m^2.
    first_mode_hz : float, optional
        Frequency of the first mode, Hz.
    zeta : float, optional
        Damping ratio of every mode (dimensionless).
    seed : int, optional
        Seed of the participation-factor generator.

    Returns
    -------
    control.StateSpace
        The model of :func:`flexible_modal_plant`, named ``flex<2 + 2N>``.
    """
    rng = np.random.default_rng(seed)
    freqs = first_mode_hz * (1 + np.arange(n_modes) ** 1.3)
    phis = 0.3 * rng.uniform(0.5, 1.0, n_modes)
    return flexible_modal_plant(inertia_kgm2, freqs, zeta, phis,
                                name=f"flex{2 + 2 * n_modes}")
