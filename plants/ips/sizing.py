"""Sizing problems of the IPS options: each option's loop, disturbance and compliant interface.

For :func:`design.sizing.size`. Each option is a plant parameter file (the
built-in one, or the user's through ``plants.registry.replacing_params``),
the option's own settings on top of it (look angle, suspension, CM offset,
sensor and actuator placement) and the calibrated sensor, actuator and crew
constants (``calibration.toml``). The loops are those of
:mod:`studies.ips_loops` (Table 2-4 gains on the option's inertia, so the
gains follow a user's telescope).

Compliant interfaces. Every option has the structural interfaces 1-2 and 2-3
(pallet; per-Hz form at their file frequencies) and, IOG and SEPB, the
gimbal-telescope interface 5-6 and the 3-4 mount (IOG soft isolators, SEPB
hard mount). The one sized is the one Section 4 of the seed sizes (Table
4-1): 5-6 for the IOG and the SEPB, 2-3 for the Floated Pallet; its stiffness
and damping scale together at constant damping ratio by the factor p, so its
frequency is ``f_file sqrt(p)`` and its stiffness ``p k_per_hz2 f_file^2``.
The others keep their file values. The interface frequency is searched over
``interface_range_hz`` (0.5-50 Hz by default), the loop bandwidth over
``bandwidth_range_hz`` (0.05-10 Hz).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from arcsec.design.constants import RAD_PER_ARCSEC
from arcsec.design.sizing import Disturbance, MarginFloors, Requirement, SizingProblem
from arcsec.plants.ips.loops import (
    CREW_INPUTS,
    SensorActuator,
    crew_direction,
    gimbal_loop,
    pallet_loop,
)
from arcsec.plants.registry import build_plant, plant_params, shared_params

#: Suspension softening of the seed's IOG study (the 1/20 suspension, L2779-2795).
SOFT_SUSPENSION_FACTOR = 0.05
#: The SEPB telescope CM offset the seed's trade uses (3.2 cm, ``ips_loops.DESIGNS``).
SEPB_OFFSET_CM = 3.2
IOG_LOOK_ANGLE_DEG = 65.0


@dataclass(frozen=True)
class IpsOption:
    """One option: plant, option settings (overrides), sensor/actuator placement, sized term.

    Attributes
    ----------
    key : str
        The option's name on the command line (``iog``, ``sepb-gimbal``, ...).
    label : str
        The option in words.
    plant : str
        The registered plant it builds (``iog``, ``sepb`` or ``fp``).
    settings : tuple of (str, str)
        Parameter overrides ``(key, value with unit)`` that make the option.
    placement : tuple of (str, str)
        Keyword arguments of the loop builder (``sensor_body``, ``actuator``).
    term : str
        The sized compliant interface (``interface_56`` or ``interface_23``).
    interfaces : str
        The compliant interfaces, sized and kept, in words.
    suspension_factor : float
        Factor on the suspension stiffness (dimensionless; 1 the file value),
        applied by :func:`suspension_overrides`.
    """

    key: str
    label: str
    plant: str
    settings: tuple[tuple[str, str], ...]
    placement: tuple[tuple[str, str], ...]
    term: str
    interfaces: str
    suspension_factor: float = 1.0


_GIMBAL_IF = ("compliant: 1-2 and 2-3 pallet interfaces and the 3-4 {mount} at their file "
              "values; sized: 5-6 gimbal-telescope interface (Table 4-1)")
OPTIONS: dict[str, IpsOption] = {o.key: o for o in (
    IpsOption("iog", f"IOG, {IOG_LOOK_ANGLE_DEG:g} deg look angle, nominal suspension, "
              "telescope gyros", "iog", (("pointing.look_angle", f"{IOG_LOOK_ANGLE_DEG} deg"),),
              (("sensor_body", "telescope"),), "interface_56",
              _GIMBAL_IF.format(mount="soft isolators")),
    IpsOption("iog-soft", f"IOG, {IOG_LOOK_ANGLE_DEG:g} deg look angle, 1/20 suspension, "
              "telescope gyros", "iog", (("pointing.look_angle", f"{IOG_LOOK_ANGLE_DEG} deg"),),
              (("sensor_body", "telescope"),), "interface_56",
              _GIMBAL_IF.format(mount="soft isolators (x1/20)"),
              suspension_factor=SOFT_SUSPENSION_FACTOR),
    IpsOption("sepb-telescope", f"SEPB, {SEPB_OFFSET_CM:g} cm CM offset, telescope gyros",
              "sepb", (("geometry.r4", f"[0, 0, {SEPB_OFFSET_CM}] cm"),),
              (("sensor_body", "telescope"),), "interface_56",
              _GIMBAL_IF.format(mount="hard mount")),
    IpsOption("sepb-gimbal", f"SEPB, {SEPB_OFFSET_CM:g} cm CM offset, gimbal gyros", "sepb",
              (("geometry.r4", f"[0, 0, {SEPB_OFFSET_CM}] cm"),), (("sensor_body", "gimbal"),),
              "interface_56", _GIMBAL_IF.format(mount="hard mount")),
    IpsOption("fp", "Floated Pallet, gyros and CMGs on body 2, line of sight on body 3", "fp",
              (), (("sensor_body", "pallet_a"), ("actuator", "cmg2")), "interface_23",
              "compliant: 1-2 floated-pallet suspension at its file value; sized: 2-3 pallet "
              "interface between the sensors (body 2) and the line of sight (body 3)"),
)}

#: Sensitivity parameters: name -> (parameter file, key per plant) or a calibration key.
SENSITIVITY_NAMES = ("telescope inertia", "suspension stiffness", "sensor bandwidth",
                     "actuator bandwidth", "crew-force amplitude")


def _scaled_text(value, factor: float, unit: str) -> str:
    v = np.ravel(np.asarray(value, dtype=float) * factor)
    if np.ndim(value) == 2:
        raise ValueError("scaling a full inertia tensor is not supported; give principal moments")
    return (f"[{', '.join(repr(float(x)) for x in v)}] {unit}" if np.ndim(value) == 1
            else f"{float(v[0])!r} {unit}")


def suspension_overrides(plant: str, params, factor: float) -> dict[str, str]:
    """Overrides scaling the option's suspension stiffness by ``factor`` (damping by sqrt).

    Parameters
    ----------
    plant : str
        ``iog`` (suspension 3-4), ``sepb`` (hard mount 3-4, per-Hz form: its
        translational frequency scales by ``sqrt(factor)``) or ``fp`` (suspension 1-2).
    params : ParamSet
        The plant's parameters (SI), whose suspension values are scaled.
    factor : float
        Factor on the stiffness (dimensionless).

    Returns
    -------
    dict of str to str
        Parameter key -> value with its unit (N/m, N*s/m or Hz).
    """
    if plant == "iog":
        return {"suspension_34.K": _scaled_text(params["suspension_34.K"], factor, "N/m"),
                "suspension_34.D": _scaled_text(params["suspension_34.D"], math.sqrt(factor),
                                                "N*s/m")}
    if plant == "sepb":  # hard mount in per-Hz form: K = K_per_hz2 f^2
        return {"interface_34.f_translational": _scaled_text(
            params["interface_34.f_translational"], math.sqrt(factor), "Hz")}
    return {"suspension_12.K": _scaled_text(params["suspension_12.K"], factor, "N/m"),
            "suspension_12.D": _scaled_text(params["suspension_12.D"], math.sqrt(factor),
                                            "N*s/m")}


def option_overrides(option: IpsOption, user: Mapping[str, str] | None = None) -> dict[str, str]:
    """The option's settings on the current parameter file, then the user's ``--set`` values.

    Parameters
    ----------
    option : IpsOption
        The option; its ``settings`` and, when its ``suspension_factor`` is not 1,
        the scaled suspension (:func:`suspension_overrides`).
    user : mapping of str to str, optional
        The user's overrides (key -> value with unit); they win over the option's.

    Returns
    -------
    dict of str to str
        Parameter key -> value with its unit.
    """
    ov = dict(option.settings)
    if option.suspension_factor != 1.0:
        ov |= suspension_overrides(option.plant, plant_params(option.plant, overrides=ov),
                                   option.suspension_factor)
    return ov | dict(user or {})


@dataclass(frozen=True)
class IpsSizing:
    """A sized-problem recipe: the option, overrides and search settings, and its problem.

    Attributes
    ----------
    option : IpsOption
        The option sized.
    overrides : tuple of (str, str)
        Plant parameter overrides (key, value with unit), the option's included.
    calibration : tuple of (str, str)
        Overrides of the ``calibration`` parameter set (sensor, actuator, crew).
    requirement : Requirement
        The pointing requirement (rad).
    floors : MarginFloors or None
        The margin floors (dB, deg, alpha); None checks no margin.
    bandwidth_range_hz : tuple of 2 float
        The loop bandwidths searched, Hz.
    interface_range_hz : tuple of 2 float
        The sized interface's rotational frequencies searched, Hz.
    """

    option: IpsOption
    overrides: tuple[tuple[str, str], ...]
    calibration: tuple[tuple[str, str], ...]
    requirement: Requirement
    floors: MarginFloors | None
    bandwidth_range_hz: tuple[float, float] = (0.05, 10.0)
    interface_range_hz: tuple[float, float] = (0.5, 50.0)

    @functools.cached_property
    def params(self):
        """The option's plant parameters with the overrides (SI)."""
        return plant_params(self.option.plant, overrides=dict(self.overrides))

    @functools.cached_property
    def sensors(self) -> SensorActuator:
        """The sensor, actuator and crew constants of the calibration with its overrides."""
        return SensorActuator.from_params(shared_params("calibration", dict(self.calibration)))

    @property
    def f_ref_hz(self) -> float:
        """The sized interface's frequency in the parameter file (Hz), p = 1."""
        return float(self.params[f"{self.option.term}.f_rotational"])

    def factor(self, f_hz: float) -> float:
        """The stiffness factor ``p`` at which the sized interface has frequency ``f_hz``.

        Parameters
        ----------
        f_hz : float
            Rotational frequency of the sized interface, Hz.

        Returns
        -------
        float
            ``(f_hz / f_ref_hz)**2`` (dimensionless).
        """
        return (f_hz / self.f_ref_hz) ** 2

    def interface_hz(self, p: float) -> float:
        """The sized interface's rotational frequency at stiffness factor ``p``.

        Parameters
        ----------
        p : float
            Stiffness factor (dimensionless; 1 the file value).

        Returns
        -------
        float
            ``f_ref_hz * sqrt(p)``, Hz.
        """
        return self.f_ref_hz * math.sqrt(p)

    def stiffness_nm_per_rad(self, p: float) -> np.ndarray:
        """Rotational stiffness per axis (N*m/rad) of the sized interface at factor ``p``.

        Parameters
        ----------
        p : float
            Stiffness factor (dimensionless; 1 the file value).

        Returns
        -------
        numpy.ndarray
            ``p k_per_hz2 f_ref_hz**2`` per axis, N*m/rad.
        """
        return p * np.asarray(self.params[f"{self.option.term}.k_per_hz2"]) * self.f_ref_hz**2

    @property
    def look_angle_deg(self) -> float:
        """The option's look angle, deg (0 when the plant has none)."""
        p = self.params
        return math.degrees(p["pointing.look_angle"]) if "pointing.look_angle" in p else 0.0

    def problem(self) -> SizingProblem:
        """The sizing problem of the recipe, for :func:`design.sizing.size`.

        The plant is rebuilt with the sized interface scaled by ``p`` (the last 8
        plants cached); the loop is the option's (:func:`plants.ips.loops.gimbal_loop`
        or :func:`plants.ips.loops.pallet_loop`) at the bandwidth; the crew force
        drives :data:`plants.ips.loops.CREW_INPUTS` along the look angle's
        direction; the error is the line-of-sight ``los_theta_x``, ``los_theta_y`` (rad).

        Returns
        -------
        SizingProblem
            With the stiffness range the factors of ``interface_range_hz``.
        """
        option, params, sa = self.option, self.params, self.sensors
        model = build_plant(option.plant, overrides=dict(self.overrides))
        make = pallet_loop if option.plant == "fp" else gimbal_loop
        placement = dict(option.placement)

        @functools.lru_cache(maxsize=8)
        def plant_at(p: float):
            return model.scaled(option.term, p).to_statespace()

        def build(bandwidth_hz: float, p: float):
            return plant_at(p), make(params, bandwidth_hz, sa, **placement)

        dist = Disturbance(sa.profile(crew_direction(self.look_angle_deg)), CREW_INPUTS,
                           ("los_theta_x", "los_theta_y"))
        lo, hi = self.interface_range_hz
        return SizingProblem(build, dist, self.requirement, self.bandwidth_range_hz,
                             (self.factor(lo), self.factor(hi)), self.floors)

    def perturbed(self, name: str) -> Callable[[float], SizingProblem]:
        """The problem with parameter ``name`` (of :data:`SENSITIVITY_NAMES`) times a factor.

        Parameters
        ----------
        name : str
            One of :data:`SENSITIVITY_NAMES`: telescope inertia (``inertia.J6``,
            FP ``inertia.J3``), suspension stiffness (:func:`suspension_overrides`),
            sensor bandwidth (``gyro.freq``), actuator bandwidth (``torquer.freq``,
            FP ``cmg.freq``) or crew-force amplitude (``crew.amplitude``).

        Returns
        -------
        callable
            ``k -> SizingProblem`` with the parameter multiplied by ``k``
            (dimensionless), as :func:`design.sizing.size` takes in ``sensitivities``.

        Raises
        ------
        KeyError
            ``name`` is not one of :data:`SENSITIVITY_NAMES`.
        """
        import dataclasses

        plant = self.option.plant

        def with_plant(ov):
            return lambda k: dataclasses.replace(
                self, overrides=tuple((dict(self.overrides) | ov(k)).items())).problem()

        def with_cal(key):
            base = shared_params("calibration", dict(self.calibration))[key]
            return lambda k: dataclasses.replace(self, calibration=tuple((
                dict(self.calibration) | {key: _scaled_text(base, k, UNITS[key])}).items())
            ).problem()

        if name == "telescope inertia":
            key = "inertia.J3" if plant == "fp" else "inertia.J6"
            return with_plant(lambda k: {key: _scaled_text(self.params[key], k, "kg*m^2")})
        if name == "suspension stiffness":
            return with_plant(lambda k: suspension_overrides(plant, self.params, k))
        if name == "sensor bandwidth":
            return with_cal("gyro.freq")
        if name == "actuator bandwidth":
            return with_cal("cmg.freq" if plant == "fp" else "torquer.freq")
        if name == "crew-force amplitude":
            return with_cal("crew.amplitude")
        raise KeyError(f"unknown sensitivity parameter '{name}' (have: "
                       f"{', '.join(SENSITIVITY_NAMES)})")


UNITS = {"gyro.freq": "Hz", "torquer.freq": "Hz", "cmg.freq": "Hz", "crew.amplitude": "N"}


def sizing_for(option_key: str, overrides: Mapping[str, str] | None = None,
               calibration: Mapping[str, str] | None = None, requirement_arcsec: float = 1.0,
               metric: str = "peak", window_s: float = 10.0,
               floors: MarginFloors | None = None) -> IpsSizing:
    """The :class:`IpsSizing` of an option with the user's overrides (plant, calibration).

    Parameters
    ----------
    option_key : str
        A key of :data:`OPTIONS`.
    overrides : mapping of str to str, optional
        The user's plant parameter overrides, as :func:`option_overrides` ``user``.
    calibration : mapping of str to str, optional
        Overrides of the ``calibration`` parameter set (key -> value with unit).
    requirement_arcsec : float
        The pointing requirement, arcsec.
    metric : str
        ``"peak"`` or ``"rpe"``, as :class:`design.sizing.Requirement`.
    window_s : float
        The RPE window, s.
    floors : MarginFloors, optional
        The margin floors; None takes the defaults of :class:`design.sizing.MarginFloors`.

    Returns
    -------
    IpsSizing
        The recipe, with the default search ranges.

    Raises
    ------
    KeyError
        ``option_key`` is not an option.
    """
    if option_key not in OPTIONS:
        raise KeyError(f"unknown option '{option_key}' (have: {', '.join(OPTIONS)})")
    option = OPTIONS[option_key]
    return IpsSizing(option, tuple(option_overrides(option, overrides).items()),
                     tuple((calibration or {}).items()),
                     Requirement(requirement_arcsec * RAD_PER_ARCSEC, metric, window_s),
                     MarginFloors() if floors is None else floors)


def size_option(sizing: IpsSizing, sensitivities=SENSITIVITY_NAMES):
    """Size one option with the sensitivities named (``design.sizing.size``).

    Parameters
    ----------
    sizing : IpsSizing
        The option's recipe.
    sensitivities : iterable of str
        Names of :data:`SENSITIVITY_NAMES` whose sensitivities are computed.

    Returns
    -------
    design.sizing.SizingResult
        As :func:`design.sizing.size`.
    """
    from arcsec.design.sizing import size

    return size(sizing.problem(), {n: sizing.perturbed(n) for n in sensitivities})


def design_point(sizing: IpsSizing) -> dict:
    """Every parameter that fixes the option's design point, in words and SI numbers.

    Parameters
    ----------
    sizing : IpsSizing
        The option's recipe.

    Returns
    -------
    dict
        Option, label, plant, look angle (deg), sensor and actuator placement, the
        sized and kept interfaces, the sized interface's file frequency (Hz), the
        suspension stiffness (N/m; SEPB: hard-mount frequency, Hz), the telescope
        CM offset (m, gimbal options), gyro and actuator bandwidths (Hz) and the
        crew-force amplitude (N).
    """
    p, option = sizing.params, sizing.option
    out = {"option": option.key, "label": option.label, "plant": option.plant,
           "look_angle_deg": sizing.look_angle_deg,
           "sensor_location": dict(option.placement).get("sensor_body", "telescope"),
           "actuator": dict(option.placement).get("actuator", "gimbal torquers"),
           "sized_interface": option.term, "compliant_interfaces": option.interfaces,
           "interface_file_hz": sizing.f_ref_hz}
    if option.plant == "iog":
        out["suspension_K_N_per_m"] = float(np.asarray(p["suspension_34.K"])[0])
    elif option.plant == "sepb":
        out["hard_mount_hz"] = float(p["interface_34.f_translational"])
    else:
        out["suspension_K_N_per_m"] = float(np.asarray(p["suspension_12.K"])[0])
    if option.plant != "fp":
        out["telescope_cm_offset_m"] = [float(x) for x in p["geometry.r4"]]
    sa = sizing.sensors
    out |= {"gyro_hz": sa.gyro_hz, "actuator_hz": sa.cmg_hz if option.plant == "fp"
            else sa.torquer_hz, "crew_amplitude_n": sa.crew_amplitude_n}
    return out


def sized_record(sizing: IpsSizing, result) -> dict:
    """The sizing result of an option with its design point, interface frequency and stiffness.

    Parameters
    ----------
    sizing : IpsSizing
        The option's recipe.
    result : design.sizing.SizingResult
        Its sizing, as :func:`size_option` returns it.

    Returns
    -------
    dict
        ``design_point`` (:func:`design_point`), the fields of
        :meth:`design.sizing.SizingResult.to_dict` and, when a stiffness was sized,
        ``interface_hz`` (Hz) and ``interface_stiffness_Nm_per_rad`` (N*m/rad per axis).
    """
    out = {"design_point": design_point(sizing), **result.to_dict()}
    if result.feasible and math.isfinite(result.stiffness):
        out["interface_hz"] = sizing.interface_hz(result.stiffness)
        out["interface_stiffness_Nm_per_rad"] = [
            float(k) for k in sizing.stiffness_nm_per_rad(result.stiffness)]
    return out
