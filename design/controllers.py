"""Classical compensators for the pointing loops.

:func:`pd_rolloff_controller` is a proportional-derivative (phase-lead) law
with a second-order low-pass roll-off, tuned on the rigid-body model
``J s²`` so that the rigid loop crosses over exactly at the requested
frequency with exactly the requested phase margin.
"""

from __future__ import annotations

import control
import numpy as np


def pd_rolloff_controller(inertia_kgm2: float, crossover_hz: float, *,
                          phase_margin_deg: float = 50.0, rolloff_ratio: float = 10.0,
                          rolloff_damping: float = 1.0,
                          name: str = "pd_rolloff") -> control.StateSpace:
    """PD + second-order roll-off ``K(s) = (kp + kd s) w_r² / (s² + 2 z_r w_r s + w_r²)``.

    ``kp`` (N·m/rad) and ``kd`` (N·m·s/rad) are chosen so that on the rigid body
    ``J s²`` the loop ``K/(J s²)`` has ``|L(j w_c)| = 1`` and phase
    ``-180° + phase_margin_deg``: the lead angle ``atan(kd w_c / kp)`` equals the
    phase margin plus the roll-off lag at w_c, and must stay below 90°.

    Parameters
    ----------
    inertia_kgm2 : float
        Rigid-body inertia ``J``, kg*m^2 (> 0).
    crossover_hz : float
        Crossover frequency of the rigid loop, Hz (> 0); ``w_c = 2 pi crossover_hz`` rad/s.
    phase_margin_deg : float, optional
        Phase margin of the rigid loop at crossover, degrees.
    rolloff_ratio : float, optional
        Roll-off frequency over crossover, ``w_r / w_c`` (dimensionless, > 0).
    rolloff_damping : float, optional
        Damping ratio ``z_r`` of the roll-off (dimensionless, > 0).
    name : str, optional
        System name of the returned StateSpace.

    Returns
    -------
    control.StateSpace
        Input ``angle_error`` (rad, reference minus measured angle), output ``torque``
        (N*m), states ``filtered_error`` (rad) and ``filtered_error_rate`` (rad/s).
        Use with negative feedback: ``L = K * G`` and closed loop ``feedback(L, 1)``.

    Raises
    ------
    ValueError
        If a size is not positive, or the phase margin needs 90° of lead or more.
    """
    if not (inertia_kgm2 > 0 and crossover_hz > 0 and rolloff_ratio > 0 and rolloff_damping > 0):
        raise ValueError("inertia, crossover, roll-off ratio and damping must be positive")
    wc = 2 * np.pi * crossover_hz
    wr = rolloff_ratio * wc
    rolloff = wr**2 / (wr**2 - wc**2 + 2j * rolloff_damping * wr * wc)
    lead = np.deg2rad(phase_margin_deg) - np.angle(rolloff)
    if not 0 < lead < np.pi / 2:
        raise ValueError(
            f"a PD lead cannot give {phase_margin_deg}° of phase margin with this roll-off "
            f"(needs {np.rad2deg(lead):.1f}° of lead, the limit is 90°)")
    magnitude = inertia_kgm2 * wc**2 / abs(rolloff)
    kp = magnitude * np.cos(lead)
    kd = magnitude * np.sin(lead) / wc
    A = [[0.0, 1.0], [-wr**2, -2 * rolloff_damping * wr]]
    B = [[0.0], [wr**2]]
    C = [[kp, kd]]
    return control.ss(A, B, C, 0.0, inputs=["angle_error"], outputs=["torque"],
                      states=["filtered_error", "filtered_error_rate"], name=name)
