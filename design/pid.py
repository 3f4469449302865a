"""PID with a second-order roll-off, loop-shaped at one crossover on any SISO plant.

The law is ``K(s) = (kp + ki/s + kd s) · R(s)`` with the roll-off
``R(s) = w_r² / (s² + 2 z_r w_r s + w_r²)``. :func:`loop_shaped_pid` picks
``kp``, ``ki``, ``kd`` so that the loop ``L = K G`` crosses over at ``w_c``
with the requested phase margin, given only the plant's response ``G(j w_c)``:
the integral corner sits at ``w_c / integral_ratio`` (``ki = kp w_c /
integral_ratio``) and the roll-off at ``w_r = rolloff_ratio · w_c``. The
complex equation ``K(j w_c) G(j w_c) = -e^{j PM}`` then fixes ``kp`` and
``kd`` uniquely. Plants with negative gain get gains of negative sign; a
design that needs ``kd`` of the opposite sign to ``kp`` (phase lag rather
than lead) is refused with the lead it would need.

:meth:`PIDRolloff.statespace` returns the law as a ``control.StateSpace`` with
states ``filtered_error`` (input units), ``filtered_error_rate`` (per s) and
``error_integral`` (times s). Its input is the error (reference minus
measurement): close the loop with negative feedback, ``u = K (r - y)``.

Gains are in actuator units per measurement unit (N*m/rad, m/rad, ...).

:func:`best_loop_shaped_pid` searches a grid of crossovers and shapes for the
design with the smallest sensitivity ``|S(j w_d)|`` at a disturbance
frequency among those whose closed loop is stable and whose disk margin
reaches a floor; stability comes from closed-loop eigenvalues and the margins
from :func:`design.margins.loop_margins`, both independent of the search.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import control
import numpy as np

from arcsec.design.freqresp import SisoResponse
from arcsec.design.lti import abcd, spectral_abscissa
from arcsec.design.margins import LoopMargins, loop_margins


@dataclass(frozen=True)
class PIDRolloff:
    """``K(s) = (kp + ki/s + kd s) w_r²/(s² + 2 z_r w_r s + w_r²)``.

    Attributes
    ----------
    kp : float
        Proportional gain, command units per error unit (e.g. N*m/rad).
    ki : float
        Integral gain, the same per second.
    kd : float
        Derivative gain, the same times seconds.
    rolloff_rad_s : float
        Roll-off frequency ``w_r``, rad/s (> 0).
    rolloff_damping : float, optional
        Roll-off damping ratio ``z_r`` (dimensionless, > 0).
    """

    kp: float
    ki: float
    kd: float
    rolloff_rad_s: float
    rolloff_damping: float = 0.7

    def __post_init__(self):
        if not (self.rolloff_rad_s > 0 and self.rolloff_damping > 0):
            raise ValueError("the roll-off frequency and damping must be > 0")

    def at(self, omega: float | np.ndarray) -> np.ndarray:
        """``K(jω)`` at ``omega``.

        Parameters
        ----------
        omega : float or numpy.ndarray
            Frequency, rad/s (> 0).

        Returns
        -------
        numpy.ndarray
            Complex response, command units per error unit.
        """
        s = 1j * np.asarray(omega, dtype=float)
        wr, zr = self.rolloff_rad_s, self.rolloff_damping
        return (self.kp + self.ki / s + self.kd * s) * wr**2 / (s**2 + 2 * zr * wr * s + wr**2)

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C)`` of the strictly proper realisation (states: see the module doc).

        Returns
        -------
        tuple of numpy.ndarray
            ``A`` (3 x 3, 1/s), ``B`` (3 x 1), ``C`` (1 x 3).
        """
        wr, zr = self.rolloff_rad_s, self.rolloff_damping
        A = np.array([[0.0, 1.0, 0.0], [-wr**2, -2 * zr * wr, 0.0], [1.0, 0.0, 0.0]])
        B = np.array([[0.0], [wr**2], [0.0]])
        C = np.array([[self.kp, self.kd, self.ki]])
        return A, B, C

    def statespace(self, name: str = "pid", input_name: str = "error",
                   output_name: str = "command") -> control.StateSpace:
        """The law as a strictly proper ``control.StateSpace`` (3 states, see module doc).

        Parameters
        ----------
        name : str, optional
            System name.
        input_name : str, optional
            Name of the error input (reference minus measurement).
        output_name : str, optional
            Name of the command output.

        Returns
        -------
        control.StateSpace
            The controller, command units per error unit.
        """
        A, B, C = self.matrices()
        return control.ss(A, B, C, 0.0, name=name, inputs=[input_name],
                          outputs=[output_name],
                          states=["filtered_error", "filtered_error_rate", "error_integral"])

    def series(self, plant) -> control.StateSpace:
        """The loop transfer ``K G`` as a ``control.StateSpace`` (``control.series``).

        Parameters
        ----------
        plant : control.StateSpace or tuple
            SISO plant ``G``, or ``(A, B, C, D)``.

        Returns
        -------
        control.StateSpace
            ``K G`` (controller states first), measurement units per error unit.
        """
        return control.series(self.statespace(), control.ss(*abcd(plant)))

    def closed_loop_matrix(self, plant) -> np.ndarray:
        """State matrix of ``feedback(K G, 1)`` (plant states first).

        With ``u = K e`` and ``e = -(C x + D u)``:
        ``[[A, B Ck], [-Bk C, Ak - Bk D Ck]]``.

        Parameters
        ----------
        plant : control.StateSpace or tuple
            SISO plant ``G``, or ``(A, B, C, D)``.

        Returns
        -------
        numpy.ndarray
            Closed-loop state matrix, 1/s.
        """
        A, B, C, D = plant
        Ak, Bk, Ck = self.matrices()
        n = A.shape[0]
        M = np.empty((n + 3, n + 3))
        M[:n, :n] = A
        M[:n, n:] = B @ Ck
        M[n:, :n] = -Bk @ C
        M[n:, n:] = Ak - Bk @ D @ Ck
        return M

    def to_dict(self) -> dict:
        """Gains and roll-off as JSON-ready numbers.

        Returns
        -------
        dict
            ``kp``, ``ki``, ``kd`` (units as the attributes), ``rolloff_hz`` (Hz) and
            ``rolloff_damping``.
        """
        return {"kp": self.kp, "ki": self.ki, "kd": self.kd,
                "rolloff_hz": self.rolloff_rad_s / (2 * math.pi),
                "rolloff_damping": self.rolloff_damping}


def loop_shaped_pid(plant_at_crossover: complex, crossover_hz: float, *,
                    phase_margin_deg: float = 45.0, integral_ratio: float = 5.0,
                    rolloff_ratio: float = 5.0, rolloff_damping: float = 0.7) -> PIDRolloff:
    """PID + roll-off giving ``|L(j w_c)| = 1`` and phase ``-180° + phase_margin_deg`` there.

    Only the crossover condition is imposed: check the margins and stability of the
    full loop (e.g. with :func:`design.margins.loop_margins`).

    Parameters
    ----------
    plant_at_crossover : complex
        ``G(j w_c)`` with ``w_c = 2π crossover_hz``, measurement units per command unit.
    crossover_hz : float
        Crossover frequency, Hz (> 0).
    phase_margin_deg : float, optional
        Phase margin at crossover, degrees.
    integral_ratio : float, optional
        ``w_c`` over the integral corner ``ki/kp`` (> 0; inf drops the integral: PD).
    rolloff_ratio : float, optional
        Roll-off frequency over ``w_c`` (> 1).
    rolloff_damping : float, optional
        Roll-off damping ratio (dimensionless).

    Returns
    -------
    PIDRolloff
        The law; gains take the sign of the plant gain.

    Raises
    ------
    ValueError
        If a ratio or the crossover is out of range, the plant response is zero, or the
        phase margin would need ``kd`` of the opposite sign to ``kp`` (phase lag).
    """
    g = complex(plant_at_crossover)
    if not (crossover_hz > 0 and integral_ratio > 0 and rolloff_ratio > 1 and g != 0):
        raise ValueError("need crossover_hz > 0, integral_ratio > 0, rolloff_ratio > 1 "
                         "and a nonzero plant response")
    wc = 2 * math.pi * crossover_hz
    wr = rolloff_ratio * wc
    rolloff = wr**2 / (wr**2 - wc**2 + 2j * rolloff_damping * wr * wc)
    target = -np.exp(1j * math.radians(phase_margin_deg))
    x = target / (g * rolloff)  # = kp + ki/(j wc) + kd j wc
    wi = wc / integral_ratio
    kp = x.real
    kd = (x.imag + kp * wi / wc) / wc
    if kp == 0 or kd * kp < 0:
        raise ValueError(
            f"a PID cannot give {phase_margin_deg}° of phase margin at {crossover_hz} Hz on "
            f"this plant: the controller would need {math.degrees(np.angle(x)):.1f}° of "
            "phase, i.e. kd of the opposite sign to kp; move the crossover or change the "
            "integral ratio")
    return PIDRolloff(kp=kp, ki=kp * wi, kd=kd, rolloff_rad_s=wr,
                      rolloff_damping=rolloff_damping)


@dataclass(frozen=True)
class PIDChoice:
    """The design :func:`best_loop_shaped_pid` picked, its shape and its verified loop.

    Attributes
    ----------
    pid : PIDRolloff
        The chosen law.
    crossover_hz : float
        Its design crossover, Hz.
    phase_margin_deg : float
        Its target phase margin, degrees.
    integral_ratio : float
        ``w_c`` over the integral corner (dimensionless).
    rolloff_ratio : float
        Roll-off over crossover (dimensionless).
    sensitivity : float
        ``|S(j w_d)|`` at the disturbance frequency (dimensionless).
    margins : LoopMargins
        Margins of the loop, verified with :func:`design.margins.loop_margins`.
    n_candidates : int
        Grid points that gave a PID.
    n_stable : int
        Of those, the ones with a stable closed loop.
    """

    pid: PIDRolloff
    crossover_hz: float
    phase_margin_deg: float
    integral_ratio: float
    rolloff_ratio: float
    sensitivity: float          # |S(j w_d)| at the disturbance frequency
    margins: LoopMargins
    n_candidates: int           # grid points that gave a PID
    n_stable: int               # of those, with a stable closed loop

    def to_dict(self) -> dict:
        """The PID's :meth:`PIDRolloff.to_dict` plus the shape and search counts.

        Returns
        -------
        dict
            Gains, ``crossover_hz`` (Hz), ``phase_margin_deg_target`` (degrees),
            ``integral_ratio``, ``rolloff_ratio``, ``sensitivity_at_disturbance``,
            ``n_candidates`` and ``n_stable``.
        """
        return {**self.pid.to_dict(), "crossover_hz": self.crossover_hz,
                "phase_margin_deg_target": self.phase_margin_deg,
                "integral_ratio": self.integral_ratio, "rolloff_ratio": self.rolloff_ratio,
                "sensitivity_at_disturbance": self.sensitivity,
                "n_candidates": self.n_candidates, "n_stable": self.n_stable}


def best_loop_shaped_pid(plant, disturbance_hz: float, *, crossovers_hz, phase_margins_deg,
                         integral_ratios, rolloff_ratios=(5.0,), rolloff_damping: float = 0.7,
                         min_disk_margin: float = 0.5, n_rigid: int = 0,
                         also_stable_on=()) -> PIDChoice:
    """Smallest ``|S(j 2π disturbance_hz)|`` over the grid, subject to stability and margins.

    Every combination of crossover, phase margin, integral ratio and roll-off
    ratio is passed to :func:`loop_shaped_pid`; combinations it refuses are
    skipped. A candidate qualifies when ``feedback(K G, 1)`` is stable
    (closed-loop eigenvalues, ``n_rigid`` at the origin discounted), its balanced
    disk margin is at least ``min_disk_margin``, and the loop closed on every plant
    of ``also_stable_on`` is stable too. Candidates are screened with the disk
    margin on the plant's default frequency grid and the winner is verified with
    :func:`design.margins.loop_margins`.

    Parameters
    ----------
    plant : control.StateSpace or tuple
        SISO plant ``G``, or ``(A, B, C, D)``.
    disturbance_hz : float
        Disturbance frequency ``w_d / 2π``, Hz.
    crossovers_hz : sequence of float
        Crossover frequencies to try, Hz.
    phase_margins_deg : sequence of float
        Phase margins to try, degrees.
    integral_ratios : sequence of float
        Integral ratios to try (see :func:`loop_shaped_pid`).
    rolloff_ratios : sequence of float, optional
        Roll-off ratios to try.
    rolloff_damping : float, optional
        Roll-off damping ratio (dimensionless).
    min_disk_margin : float, optional
        Smallest balanced disk margin ``alpha`` accepted (dimensionless).
    n_rigid : int, optional
        Closed-loop eigenvalues at the origin not counted against stability.
    also_stable_on : sequence, optional
        Further plants (e.g. parameter corners, ``(A, B, C, D)`` or StateSpace) on
        which the loop must be stable.

    Returns
    -------
    PIDChoice
        The best qualifying design.

    Raises
    ------
    ValueError
        If no design on the grid qualifies.
    """
    resp = SisoResponse(plant)
    grid = resp.default_grid(n_log=400)
    g_grid = resp(grid)
    wd = 2 * math.pi * disturbance_hz
    g_d = resp.at(wd)
    g_c = {fc: resp.at(2 * math.pi * fc) for fc in crossovers_hz}
    nominal, corners = abcd(plant), [abcd(g) for g in also_stable_on]

    def stable(pid: PIDRolloff, mats) -> bool:
        return spectral_abscissa(pid.closed_loop_matrix(mats), n_rigid) < 0

    screened = []
    n_pid = n_stable = 0
    for fc, pm, ir, rr in itertools.product(crossovers_hz, phase_margins_deg, integral_ratios,
                                            rolloff_ratios):
        try:
            pid = loop_shaped_pid(g_c[fc], fc, phase_margin_deg=pm, integral_ratio=ir,
                                  rolloff_ratio=rr, rolloff_damping=rolloff_damping)
        except ValueError:
            continue
        n_pid += 1
        if not stable(pid, nominal):
            continue
        n_stable += 1
        disk = 1.0 / np.max(np.abs(1.0 / (1.0 + pid.at(grid) * g_grid) - 0.5))
        if disk >= min_disk_margin:
            sensitivity = abs(1.0 / (1.0 + complex(pid.at(wd)) * g_d))
            screened.append((sensitivity, fc, pm, ir, rr, pid))
    screened.sort(key=lambda c: c[:5])
    for sensitivity, fc, pm, ir, rr, pid in screened:
        if not all(stable(pid, mats) for mats in corners):
            continue
        margins = loop_margins(pid.series(plant), n_rigid=n_rigid)
        if margins.disk.alpha >= min_disk_margin:
            return PIDChoice(pid, fc, pm, ir, rr, sensitivity, margins, n_pid, n_stable)
    raise ValueError(f"no PID on the grid gives a stable loop with disk margin >= "
                     f"{min_disk_margin} ({n_pid} designs, {n_stable} stable)")
