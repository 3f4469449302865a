"""Figures of merit of one IPS option carrying one payload, and the sweep's chunk function.

Per payload (:func:`evaluate`, through :func:`design_metrics`), with the loop
redesigned for it (Table 2-4 gains on the payload's inertia, calibrated sensor
and actuator constants):

* ``stable``: every closed-loop eigenvalue but the free ones at the origin
  (:func:`design.loops.free_eigenvalue_count`) in the open left half-plane,
  gyros placed as :data:`PLACEMENTS`;
  ``abscissa_per_s`` their largest real part (1/s);
* ``disk_margin``: the smallest balanced loop-at-a-time disk margin over the
  three actuators (:func:`design.disk_margin.worst_channel_disk_margin`), 0
  when unstable;
* ``peak_arcsec``: peak line-of-sight error under the crew-motion profile,
  its force direction rotating with the look angle
  (:func:`studies.ips_loops.crew_direction`), 30 s at 5 ms; inf when unstable;
* ``neutral_hz``: the interface frequency below which the loop is unstable
  (neutral stability, :func:`design.stiffness.neutral_stiffness` on the
  interface that carries the payload, at constant damping ratio), searched
  over ``neutral_range_hz`` on a geometric grid of :data:`NEUTRAL_GRID` points
  walked down from the top, with the dips between grid points probed for
  islands of instability narrower than a grid step; NaN when the loop is stable
  down to the bottom of the range, inf when unstable at its top. The stiffness
  per axis is ``J (2 pi f)^2`` (N*m/rad).

:func:`evaluate_chunk` evaluates a :class:`PayloadChunk` (one option, a run
of consecutive payloads) into an ``xarray.Dataset`` over ``(option, payload)``
for :func:`studies.sweep_exec.run_chunks`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from arcsec.design.disk_margin import worst_channel_disk_margin
from arcsec.design.loops import (
    PointingLoop,
    close_loop,
    free_eigenvalue_count,
)
from arcsec.design.lti import flexible_eigenvalues
from arcsec.design.stiffness import loop_family, neutral_stiffness
from arcsec.plants.ips.crew import CrewMotionProfile
from arcsec.plants.ips.loops import (
    PLACEMENT,
    SensorActuator,
    calibrated,
    crew_direction,
    gimbal_loop,
    pallet_loop,
    peak_los_arcsec,
)
from arcsec.plants.ips.payload_family import FACTORS, Payload, gimbal_overrides, pallet_overrides
from arcsec.plants.params import ParamSet
from arcsec.plants.registry import get_entry, plant_params
from arcsec.plants.second_order import SecondOrderModel
from arcsec.studies.framework.sweep_exec import Chunk

#: Interface that carries the payload, per option.
CARRIER = {"iog": "interface_56", "sepb": "interface_56", "fp": "interface_23"}
#: Gyro (and CMG) placement per option, as the seed recommends (Tables 6-3 to 6-5): IOG
#: gyros on the telescope, SEPB gyros on the inner gimbal, FP as :mod:`studies.fp_pointing`.
PLACEMENTS = {"iog": {"sensor_body": "telescope"}, "sepb": {"sensor_body": "gimbal"},
              "fp": PLACEMENT}
METRIC_UNITS = {"stable": "1", "abscissa_per_s": "1/s", "disk_margin": "1",
                "peak_arcsec": "arcsec", "neutral_hz": "Hz"}
FACTOR_UNITS = {"mass_kg": "kg", "extent_x_m": "m", "extent_y_m": "m", "extent_z_m": "m",
                "cm_offset_m": "m", "interface_hz": "Hz", "look_angle_deg": "deg"}
#: Grid points of the neutral-stiffness scan over the search range.
NEUTRAL_GRID = 30


@dataclass(frozen=True, eq=False)
class OptionModel:
    """What every payload of one option shares: nominal parameters and loop settings.

    ``bandwidth_hz`` is the loop bandwidth (Hz), ``neutral_range_hz`` the
    interface frequencies (Hz) searched for neutral stability, ``reference``
    the telescope (kg, kg*m^2) the FP body 3 holds in Table 2-3.
    """

    option: str
    base: ParamSet
    sa: SensorActuator
    bandwidth_hz: float
    neutral_range_hz: tuple[float, float]
    reference: tuple[float, np.ndarray]

    @classmethod
    def load(cls, option: str, bandwidth_hz: float,
             neutral_range_hz: tuple[float, float]) -> OptionModel:
        seed_telescope = plant_params("iog")  # Table 2-1 telescope, held by the FP body 3
        return cls(option, plant_params(option), calibrated(), bandwidth_hz, neutral_range_hz,
                   (seed_telescope["mass.m6"], seed_telescope["inertia.J6"]))

    def overrides(self, payload: Payload) -> dict[str, str]:
        if self.option == "fp":
            return pallet_overrides(payload, self.base, *self.reference)
        return gimbal_overrides(payload, self.base)

    def loop(self, p: ParamSet):
        build = pallet_loop if self.option == "fp" else gimbal_loop
        return build(p, self.bandwidth_hz, self.sa, **PLACEMENTS[self.option])


@dataclass(frozen=True, eq=False)
class PayloadChunk:
    """Payloads ``start .. start + len(values) - 1`` of the family on ``model``'s option.

    ``values`` has shape (k, 7), columns :data:`studies.payload_family.FACTORS`.
    The model travels with the chunk, so workers use the caller's parameter
    files (``--params``) and calibration.
    """

    model: OptionModel
    start: int
    values: np.ndarray


def _neutral_hz(model: SecondOrderModel, loop: PointingLoop, n_free: int, f_hz: float,
                search_hz: tuple[float, float], term: str) -> float:
    """Neutral-stability frequency (Hz) of interface ``term`` sampled at ``f_hz``."""
    family = loop_family(model, term, loop, n_free)
    lo, hi = ((f / f_hz) ** 2 for f in search_hz)
    neutral = neutral_stiffness(family, lo, hi, n_grid=NEUTRAL_GRID, complete=False)
    if math.isinf(neutral.factor):
        return math.inf
    return f_hz * math.sqrt(neutral.factor) if neutral.required else math.nan


def design_metrics(model: SecondOrderModel, loop: PointingLoop, profile: CrewMotionProfile,
                   carrier: str, interface_hz: float,
                   neutral_range_hz: tuple[float, float]) -> dict[str, float]:
    """The metrics of :data:`METRIC_UNITS` of ``loop`` closed around ``model``.

    ``profile`` is the crew disturbance (on the ``crew_F*`` inputs, error on
    ``los_theta_x/y``); ``carrier`` the connection of ``model`` whose
    stiffness is scanned for neutral stability, at ``interface_hz`` (Hz) in the model.
    """
    plant = model.to_statespace()
    closed = close_loop(plant, loop)
    n_free = free_eigenvalue_count(plant, loop)
    poles = flexible_eigenvalues(np.linalg.eigvals(closed.A), n_free, closed.A)
    abscissa = float(poles.real.max())
    stable = abscissa < 0
    if stable:
        disk = worst_channel_disk_margin(plant, loop, poles)
        peak = peak_los_arcsec(closed, profile)
    else:
        disk, peak = 0.0, math.inf
    neutral = _neutral_hz(model, loop, n_free, interface_hz, neutral_range_hz, carrier)
    return {"stable": stable, "abscissa_per_s": abscissa, "disk_margin": disk,
            "peak_arcsec": peak, "neutral_hz": neutral}


def evaluate(option_model: OptionModel, payload: Payload) -> dict[str, float]:
    """The metrics of :data:`METRIC_UNITS` for one payload on one option."""
    p = option_model.base.with_overrides(option_model.overrides(payload), origin="payload")
    return design_metrics(get_entry(option_model.option).builder(p), option_model.loop(p),
                          option_model.sa.profile(crew_direction(payload.look_angle_deg)),
                          CARRIER[option_model.option], payload.interface_hz,
                          option_model.neutral_range_hz)


def evaluate_chunk(chunk: Chunk) -> xr.Dataset:
    """Inputs and metrics of the payloads of ``chunk.work`` (a :class:`PayloadChunk`)."""
    work: PayloadChunk = chunk.work
    payloads = [Payload.from_row(row) for row in work.values]
    rows = [evaluate(work.model, x) for x in payloads]
    dims = ("option", "payload")

    def variable(values, units: str, dtype=float):
        return dims, np.asarray(values, dtype=dtype)[None, :], {"units": units}

    data = {name: variable(work.values[:, j], FACTOR_UNITS[name])
            for j, name in enumerate(FACTORS)}
    data["inertia_kgm2"] = (dims + ("axis",), np.array([[x.inertia_kgm2 for x in payloads]]),
                            {"units": "kg*m^2"})
    for name, units in METRIC_UNITS.items():
        data[name] = variable([r[name] for r in rows], units,
                              bool if name == "stable" else float)
    return xr.Dataset(data, coords={"option": [work.model.option],
                                    "payload": np.arange(work.start, work.start + len(rows)),
                                    "axis": ["x", "y", "z"]})
