"""Pointing loops of the three IPS options and their crew-motion pointing error.

IOG and SEPB: a hinge-torque loop per telescope axis, gyros on the telescope
(body 6) or the inner gimbal (body 5), Table 2-4 gains on ``J5 + J6`` (the
Table 2-5 check), gimbal torquers as actuators. Floated Pallet: a CMG loop per
pallet axis on body 2 or 3 with gains on the whole pallet ``J2 + J3`` (ref.
11.5: not stated in the seed). Sensor and actuator dynamics come from the
calibrated parameter set (``plants/params/calibration.toml``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arcsec.design.constants import ARCSEC_PER_RAD
from arcsec.design.loops import CMG, Gyro, LoopChannel, PointingLoop, Torquer, close_loop
from arcsec.design.timeresponse import simulate_profile
from arcsec.plants.ips.crew import CrewMotionProfile
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.params import ParamSet
from arcsec.plants.registry import build_plant, plant_params, shared_params

CREW_INPUTS = ("crew_Fx", "crew_Fy", "crew_Fz")


@dataclass(frozen=True)
class SensorActuator:
    """Gyro and actuator constants and the crew-force profile.

    Attributes
    ----------
    gyro_hz : float
        Gyro natural frequency, Hz.
    gyro_damping : float
        Gyro damping ratio.
    torquer_hz : float
        Gimbal torquer corner frequency, Hz.
    cmg_hz : float
        CMG natural frequency, Hz.
    cmg_damping : float
        CMG damping ratio.
    crew_amplitude_n : float
        Crew force amplitude, N.
    crew_shape : str, optional
        Crew profile shape; "A", the reconstruction that fits the OCR'd transform
        best (ref. section 5).
    crew_interval_s : float, optional
        Crew pulse interval, s.
    """

    gyro_hz: float
    gyro_damping: float
    torquer_hz: float
    cmg_hz: float
    cmg_damping: float
    crew_amplitude_n: float
    crew_shape: str = "A"
    crew_interval_s: float = 0.8

    @classmethod
    def from_params(cls, p: ParamSet) -> SensorActuator:
        """The constants of a ``calibration`` parameter set (crew shape "A").

        Parameters
        ----------
        p : ParamSet
            Set with ``gyro.*``, ``torquer.freq``, ``cmg.*`` and ``crew.*`` entries (SI).

        Returns
        -------
        SensorActuator
            The constants.
        """
        return cls(p["gyro.freq"], p["gyro.damping"], p["torquer.freq"], p["cmg.freq"],
                   p["cmg.damping"], p["crew.amplitude"], "A", p["crew.pulse_interval"])

    def profile(self, direction) -> CrewMotionProfile:
        """The crew-motion profile along ``direction``, starting at 1 s.

        Parameters
        ----------
        direction : sequence of float
            Force direction in orbiter axes.

        Returns
        -------
        CrewMotionProfile
            Profile with this object's shape, interval (s) and amplitude (N).
        """
        return CrewMotionProfile(self.crew_shape, self.crew_interval_s, self.crew_amplitude_n,
                                 tuple(direction), start_s=1.0)


def crew_direction(look_angle_deg: float) -> tuple[float, float, float]:
    """Crew-force direction (orbiter axes) for a look angle: y at 0 deg, z at 90 deg.

    The seed applies the force along y at 0 deg and along z at 90 deg (L2672-2674)
    and does not say what it used in between; arcsec rotates it with the look angle.

    Parameters
    ----------
    look_angle_deg : float
        Look angle, degrees.

    Returns
    -------
    tuple of float
        Unit vector ``(0, cos, sin)`` of the look angle.
    """
    r = np.radians(look_angle_deg)
    return (0.0, float(np.cos(r)), float(np.sin(r)))


def calibrated() -> SensorActuator:
    """The calibrated sensor, actuator and crew constants every study uses.

    Returns
    -------
    SensorActuator
        Constants of the shared ``calibration`` parameter file.
    """
    return SensorActuator.from_params(shared_params("calibration"))


def gimbal_loop(p: ParamSet, bandwidth_hz: float, sa: SensorActuator,
                sensor_body: str = "telescope") -> PointingLoop:
    """Hinge-torque loop of an IOG or SEPB parameter set (3 telescope axes).

    Parameters
    ----------
    p : ParamSet
        Parameter set of the plant (its inertias set the gains).
    bandwidth_hz : float
        Loop bandwidth of the Table 2-4 gains, Hz.
    sa : SensorActuator
        Sensor, actuator and crew constants.
    sensor_body : str, optional
        Body whose rates the gyros read.

    Returns
    -------
    PointingLoop
        Three channels from ``<sensor_body>_omega_<ax>`` (rad/s) to ``hinge_T<ax>``
        (N*m) with gyro and torquer dynamics.
    """
    J = p["inertia.J5"] + p["inertia.J6"]
    return PointingLoop(tuple(
        LoopChannel(f"{sensor_body}_omega_{a}", f"hinge_T{a}", table_gains(J[i], bandwidth_hz),
                    Gyro(sa.gyro_hz, sa.gyro_damping), Torquer(sa.torquer_hz))
        for i, a in enumerate("xyz")))


def pallet_loop(p: ParamSet, bandwidth_hz: float, sa: SensorActuator,
                sensor_body: str = "pallet_b", actuator: str = "cmg3",
                gain_inertia=None) -> PointingLoop:
    """CMG loop of the Floated Pallet (3 pallet axes), gains on J2 + J3 by default.

    Parameters
    ----------
    p : ParamSet
        Parameter set of the plant (its inertias set the gains).
    bandwidth_hz : float
        Loop bandwidth of the Table 2-4 gains, Hz.
    sa : SensorActuator
        Sensor, actuator and crew constants.
    sensor_body : str, optional
        Body whose rates the gyros read.
    actuator : str, optional
        Name prefix of the CMG torque inputs.
    gain_inertia : sequence of float, optional
        Principal inertias (kg*m^2) the Table 2-4 gains are set on; default ``J2 + J3``
        (ref. 11.5: the seed does not say which inertia it used).

    Returns
    -------
    PointingLoop
        Three channels from ``<sensor_body>_omega_<ax>`` (rad/s) to ``<actuator>_T<ax>``
        (N*m) with gyro and CMG dynamics.
    """
    J = p["inertia.J2"] + p["inertia.J3"] if gain_inertia is None else gain_inertia
    return PointingLoop(tuple(
        LoopChannel(f"{sensor_body}_omega_{a}", f"{actuator}_T{a}",
                    table_gains(J[i], bandwidth_hz), Gyro(sa.gyro_hz, sa.gyro_damping),
                    CMG(sa.cmg_hz, sa.cmg_damping))
        for i, a in enumerate("xyz")))


def closed_ips(name: str, overrides: dict[str, str], bandwidth_hz: float,
               sa: SensorActuator, **placement):
    """Closed loop of plant ``name`` (iog, sepb, fp) with the given overrides.

    Parameters
    ----------
    name : {"iog", "sepb", "fp"}
        Plant name.
    overrides : dict of str to str
        Parameter overrides (value strings with units).
    bandwidth_hz : float
        Loop bandwidth of the Table 2-4 gains, Hz.
    sa : SensorActuator
        Sensor, actuator and crew constants.
    **placement
        Keyword arguments of :func:`gimbal_loop` or :func:`pallet_loop`
        (``sensor_body``, ``actuator``).

    Returns
    -------
    control.StateSpace
        The closed loop (:func:`design.loops.close_loop`).
    """
    p = plant_params(name, overrides=overrides)
    plant = build_plant(name, overrides=overrides).to_statespace()
    loop = (pallet_loop if name == "fp" else gimbal_loop)(p, bandwidth_hz, sa, **placement)
    return close_loop(plant, loop)


def peak_los_arcsec(closed, profile: CrewMotionProfile, t_end_s: float = 30.0,
                    dt_s: float = 0.005) -> float:
    """Peak line-of-sight error (vector norm of the two axes) under crew motion.

    Parameters
    ----------
    closed : control.StateSpace
        Closed loop with the crew force inputs and ``los_theta_x``/``los_theta_y`` outputs (rad).
    profile : CrewMotionProfile
        Crew force profile (N).
    t_end_s : float, optional
        Simulated time, s.
    dt_s : float, optional
        Output step, s.

    Returns
    -------
    float
        Peak error, arcsec.
    """
    r = simulate_profile(closed, profile, t_end_s, dt_s, CREW_INPUTS,
                         outputs=("los_theta_x", "los_theta_y"))
    return float(np.max(np.linalg.norm(r.y, axis=1)) * ARCSEC_PER_RAD)


def iog_peak_arcsec(look_angle_deg: float, bandwidth_hz: float, sa: SensorActuator,
                    overrides: dict[str, str] | None = None,
                    sensor_body: str = "telescope") -> float:
    """Peak IOG line-of-sight error under crew motion at a look angle.

    Parameters
    ----------
    look_angle_deg : float
        Look angle, degrees (sets the crew-force direction).
    bandwidth_hz : float
        Loop bandwidth of the Table 2-4 gains, Hz.
    sa : SensorActuator
        Sensor, actuator and crew constants.
    overrides : dict of str to str, optional
        Parameter overrides of the IOG plant.
    sensor_body : str, optional
        Body whose rates the gyros read.

    Returns
    -------
    float
        Peak error, arcsec.
    """
    ov = {"pointing.look_angle": f"{look_angle_deg} deg", **(overrides or {})}
    closed = closed_ips("iog", ov, bandwidth_hz, sa, sensor_body=sensor_body)
    return peak_los_arcsec(closed, sa.profile(crew_direction(look_angle_deg)))


def bandwidth_for(peak_of_f, requirement_arcsec: float = 1.0, lo_hz: float = 0.2,
                  hi_hz: float = 10.0) -> float:
    """Smallest loop bandwidth in [lo, hi] whose peak error meets the requirement.

    Scans a log grid, then refines the first crossing with Brent's method.

    Parameters
    ----------
    peak_of_f : callable
        ``peak_of_f(f)`` gives the peak error (arcsec) at bandwidth f (Hz).
    requirement_arcsec : float, optional
        Allowed peak error, arcsec.
    lo_hz, hi_hz : float, optional
        Search interval, Hz.

    Returns
    -------
    float
        The bandwidth, Hz; NaN when the requirement is never met.
    """
    import scipy.optimize

    grid = np.geomspace(lo_hz, hi_hz, 12)
    excess = [np.log(peak_of_f(f) / requirement_arcsec) for f in grid]
    for i in range(len(grid) - 1):
        if excess[i] > 0 >= excess[i + 1]:
            return float(scipy.optimize.brentq(
                lambda f: np.log(peak_of_f(f) / requirement_arcsec), grid[i], grid[i + 1],
                xtol=1e-4 * grid[i]))
    return float(grid[0]) if excess[0] <= 0 else float("nan")


@dataclass(frozen=True)
class NominalDesign:
    """A nominal pointing design: plant overrides, loop bandwidth, sensor placement.

    Attributes
    ----------
    label : str
        Plant name (iog, sepb, fp).
    overrides : tuple of tuple of str
        Parameter overrides as ``(key, value with units)`` pairs.
    bandwidth_hz : float
        Loop bandwidth, Hz.
    placement : tuple of tuple of str
        Keyword arguments of the loop builder as ``(name, value)`` pairs.
    """

    label: str
    overrides: tuple[tuple[str, str], ...]
    bandwidth_hz: float
    placement: tuple[tuple[str, str], ...]


#: The nominal design of each option that the Section 7 studies (noise, sampling,
#: friction, pointing budget) analyse: the Table 2-4 gains at the seed's bandwidths,
#: 0 deg look angle; the SEPB with the seed's 3.2 cm CM offset (the Table 2-2 SEPB has
#: its CM at the gimbal point and no crew-motion error).
DESIGNS = {
    "iog": NominalDesign("IOG, 2 Hz loop, telescope gyros, 0 deg look angle", (), 2.0,
                         (("sensor_body", "telescope"),)),
    "sepb": NominalDesign("SEPB, 1 Hz loop, 3.2 cm CM offset",
                          (("geometry.r4", "[0, 0, 3.2] cm"),), 1.0, ()),
    "fp": NominalDesign("Floated Pallet, 1 Hz loop, gyros and CMGs on body 2", (), 1.0,
                        (("sensor_body", "pallet_a"), ("actuator", "cmg2"))),
}


def nominal_margins(plant_name: str, overrides: dict[str, str], bandwidth_hz: float,
                    sa: SensorActuator, **placement):
    """Loop-at-a-time margins of every axis of a nominal design, one row per axis.

    Parameters
    ----------
    plant_name : {"iog", "sepb", "fp"}
        Plant name.
    overrides : dict of str to str
        Parameter overrides.
    bandwidth_hz : float
        Loop bandwidth of the Table 2-4 gains, Hz.
    sa : SensorActuator
        Sensor, actuator and crew constants.
    **placement
        Keyword arguments of the loop builder.

    Returns
    -------
    pandas.DataFrame
        Columns ``axis``, ``stable``, ``gain_margin_db`` and ``lower_gain_margin_db``
        (dB), ``phase_margin_deg`` (degrees), ``delay_margin_s`` (s), ``disk_alpha``,
        ``disk_gain_margin_db`` (dB), ``disk_phase_margin_deg`` (degrees) and ``ms``
        (peak sensitivity).
    """
    import pandas as pd

    from arcsec.design.loops import free_eigenvalue_count, loop_transfer
    from arcsec.design.margins import loop_margins

    p = plant_params(plant_name, overrides=overrides)
    plant = build_plant(plant_name, overrides=overrides).to_statespace()
    loop = (pallet_loop if plant_name == "fp" else gimbal_loop)(p, bandwidth_hz, sa,
                                                                 **placement)
    n_free = free_eigenvalue_count(plant, loop)
    rows = []
    for i, channel in enumerate(loop.channels):
        m = loop_margins(loop_transfer(plant, loop, "actuator", i), n_rigid=n_free,
                         allow_unstable=True)
        rows.append({"axis": channel.actuator_input, "stable": m.stable,
                     "gain_margin_db": m.gain_margin_db,
                     "lower_gain_margin_db": m.lower_gain_margin_db,
                     "phase_margin_deg": m.phase_margin_deg, "delay_margin_s": m.delay_margin_s,
                     "disk_alpha": m.disk.alpha, "disk_gain_margin_db": m.disk.gain_margin_db[1],
                     "disk_phase_margin_deg": m.disk.phase_margin_deg, "ms": m.ms.value})
    return pd.DataFrame(rows)


#: Floated Pallet loop placement: gyros on pallet a, CMG 2 actuating (ref. 11.5).
PLACEMENT = {"sensor_body": "pallet_a", "actuator": "cmg2"}


def fp_peak_arcsec(bandwidth_hz: float, sa, overrides=None) -> float:
    """Peak Floated Pallet line-of-sight error under crew motion along y.

    Gyros on ``pallet_a``, CMG torque on ``cmg2``.

    Parameters
    ----------
    bandwidth_hz : float
        Loop bandwidth of the Table 2-4 gains, Hz.
    sa : SensorActuator
        Sensor, actuator and crew constants.
    overrides : dict of str to str, optional
        Parameter overrides of the FP plant.

    Returns
    -------
    float
        Peak error, arcsec.
    """
    closed = closed_ips("fp", overrides or {}, bandwidth_hz, sa, **PLACEMENT)
    return peak_los_arcsec(closed, sa.profile((0.0, 1.0, 0.0)))


def sepb_peak_arcsec(offset_cm: float, bandwidth_hz: float, sa) -> float:
    """Peak SEPB line-of-sight error under crew motion along y, for a telescope CM offset.

    Parameters
    ----------
    offset_cm : float
        z offset of the telescope CM from the gimbal (``geometry.r4``), cm.
    bandwidth_hz : float
        Loop bandwidth of the Table 2-4 gains, Hz.
    sa : SensorActuator
        Sensor, actuator and crew constants.

    Returns
    -------
    float
        Peak error, arcsec.
    """
    closed = closed_ips("sepb", {"geometry.r4": f"[0, 0, {offset_cm}] cm"}, bandwidth_hz, sa)
    return peak_los_arcsec(closed, sa.profile((0.0, 1.0, 0.0)))
