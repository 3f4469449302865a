"""The calibration fit: its targets, its residuals and the bounded least-squares solve.

Shared by the ``calibration`` study (the default fit, whose result is
``plants/params/calibration.toml``) and the ``calibration-validation`` study
(leave-one-out refits on a subset of the residuals). Study modules never import
each other, so the fit lives here, beside :mod:`interface_rows`.

Residuals (log units, equal weight; names are the calibration items):

* rigid ``k`` in H2, H3, H9 (two cases), H10: ``log(peak_k / peak_H1) -
  log(seed_k / seed_H1)``, the ratio to H1 because B is set exactly by H1;
* Table 4-1 row ``k``: ``0.5 log(k_ours / k_seed)`` = ``log(f_ours / f_seed)``
  of the neutral interface stiffness.

Free constants: the gyro natural frequency, the gimbal-torquer corner and the
CMG natural frequency (Hz), fitted as ``log(Hz)`` within :data:`BOUNDS_HZ`;
the damping ratios stay at the calibration file's values.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from arcsec.plants.ips.loops import (
    SensorActuator,
    calibrated,
    closed_ips,
    crew_direction,
    peak_los_arcsec,
)
from arcsec.studies import calibration_targets
from arcsec.studies.ips.interface_rows import ROW, table_4_1_residuals

SOFT_SUSPENSION = {"suspension_34.K": "[125, 125, 125] N/m",
                   "suspension_34.D": "[59.93, 59.93, 59.93] N*s/m"}
BOUNDS_HZ = {"gyro_hz": (5.0, 50.0), "torquer_hz": (5.0, 100.0), "cmg_hz": (2.0, 20.0)}


@dataclass(frozen=True)
class Target:
    """One seed result used as a calibration target: a case and its peak error (arcsec)."""

    item: str
    plant: str
    overrides: tuple[tuple[str, str], ...]
    bandwidth_hz: float
    look_angle_deg: float
    seed_arcsec: float
    source: str
    placement: tuple[tuple[str, str], ...] = ()

    def peak_per_newton(self, sa: SensorActuator) -> float:
        unit = dataclasses.replace(sa, crew_amplitude_n=1.0)
        closed = closed_ips(self.plant, dict(self.overrides), self.bandwidth_hz, unit,
                            **dict(self.placement))
        return peak_los_arcsec(closed, unit.profile(crew_direction(self.look_angle_deg)))


TARGETS = (
    Target("H1", "iog", (("pointing.look_angle", "0 deg"),), 2.0, 0.0, 1.0, "L2671-2674"),
    Target("H2", "iog", (("pointing.look_angle", "65 deg"),), 2.0, 65.0, 9.0, "L2776-2777"),
    Target("H3", "iog", (("pointing.look_angle", "65 deg"), *SOFT_SUSPENSION.items()), 2.0,
           65.0, 0.5, "L2785-2795"),
    Target("H9 (1 Hz, 3.2 cm)", "sepb", (("geometry.r4", "[0, 0, 3.2] cm"),), 1.0, 0.0, 1.0,
           "L3143"),
    Target("H9 (2 Hz, 8.9 cm)", "sepb", (("geometry.r4", "[0, 0, 8.9] cm"),), 2.0, 0.0, 1.0,
           "L3143"),
    Target("H10", "fp", (), 1.0, 0.0, 1.0, "L3148-3152",
           (("sensor_body", "pallet_a"), ("actuator", "cmg2"))),
)
TARGET = {t.item: t for t in TARGETS}

#: Table 4-1 neutral-stability rows fitted (see the calibration study for the SEPB gimbal row).
TABLE_4_1_FITTED = calibration_targets.TABLE_4_1
if tuple(t.item for t in TARGETS) != calibration_targets.RIGID:
    raise ImportError("calibration TARGETS and arcsec.studies.calibration_targets.RIGID differ")
TABLE_4_1_REPORTED = ("sepb-gimbal",)
#: Every residual of the default fit, in its order.
RESIDUALS = tuple(t.item for t in TARGETS[1:]) + TABLE_4_1_FITTED

#: ``quantities(sa, names) -> {name: value}``: peak per newton (arcsec/N) of a rigid
#: target, ``log(f_ours / f_seed)`` of a Table 4-1 row.
Quantities = Callable[[SensorActuator, Sequence[str]], dict[str, float]]


def with_constants(sa: SensorActuator, free: Sequence[str], x) -> SensorActuator:
    """``sa`` with the constants ``free`` set to ``exp(x)`` (Hz)."""
    return dataclasses.replace(sa, **dict(zip(free, np.exp(x).tolist(), strict=True)))


def frequency_log_ratios(sa: SensorActuator, keys) -> dict[str, float]:
    """``log(f_ours / f_seed)`` of the neutral interface frequency of Table 4-1 rows."""
    return {k: 0.5 * v for k, v in table_4_1_residuals(sa, [ROW[k] for k in keys]).items()}


def target_quantities(sa: SensorActuator, names: Sequence[str]) -> dict[str, float]:
    """Peak per newton (arcsec/N) of rigid targets and the log frequency ratio of rows."""
    out = {n: TARGET[n].peak_per_newton(sa) for n in names if n in TARGET}
    return out | frequency_log_ratios(sa, [n for n in names if n not in TARGET])


def needed(names: Sequence[str]) -> tuple[str, ...]:
    """The quantities the residuals ``names`` need (a rigid residual also needs H1)."""
    rigid = [n for n in names if n in TARGET]
    return (("H1",) if rigid and "H1" not in rigid else ()) + tuple(names)


def residuals_of(q: dict[str, float], names: Sequence[str]) -> dict[str, float]:
    """The residuals ``names`` (log units) from the quantities ``q``."""
    h1 = TARGETS[0]
    return {n: (math.log(q[n] / q[h1.item]) - math.log(TARGET[n].seed_arcsec / h1.seed_arcsec)
                if n in TARGET else q[n]) for n in names}


def fit_constants(max_evaluations: int = 40, residuals: Sequence[str] = RESIDUALS,
                  free: Sequence[str] = tuple(BOUNDS_HZ), start: SensorActuator | None = None,
                  quantities: Quantities = target_quantities,
                  ) -> tuple[SensorActuator, dict[str, float], scipy.optimize.OptimizeResult]:
    """Fit the constants ``free`` to the ``residuals``, then set B by H1.

    ``least_squares`` (bounded, ``diff_step`` 0.05 in log Hz) from ``start``
    (default: the calibration file). Returns the fitted constants with B, the
    peak per newton (arcsec/N) of every rigid target, and the solver result.
    """
    start = start or calibrated()
    names = tuple(residuals)

    def vector(x):
        q = quantities(with_constants(start, free, x), needed(names))
        r = residuals_of(q, names)
        return [r[n] for n in names]

    lo, hi = (np.log([BOUNDS_HZ[k][i] for k in free]) for i in (0, 1))
    x0 = np.log([getattr(start, k) for k in free])
    sol = scipy.optimize.least_squares(vector, x0, bounds=(lo, hi),
                                       max_nfev=max_evaluations, diff_step=0.05)
    sa = with_constants(start, free, sol.x)
    peaks = {t.item: t.peak_per_newton(sa) for t in TARGETS}
    amplitude = TARGETS[0].seed_arcsec / peaks["H1"]
    return dataclasses.replace(sa, crew_amplitude_n=amplitude), peaks, sol
