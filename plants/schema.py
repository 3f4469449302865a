"""Parameter schemas: which keys each kind of parameter file holds, with units and rules.

Kinds:
    ``ips-iog``   Inside-Out Gimbal six-body model (seed 000 Table 2-1)
    ``ips-sepb``  Standard Experiment Pointing Base six-body model (Table 2-2)
    ``ips-fp``    Floated Pallet, bodies 1-3 of the six-body model (Table 2-3)
    ``two-body``  IOG two-body stability model (Table 3-1)
    ``slewing``   IOG three-body slewing model (Tables 2-5 and 5-1)
    ``calibration`` the values the OCR lost (sensor, actuator, crew force), fitted
"""

from __future__ import annotations

from arcsec.plants.params import Spec, relation

V3 = "vec3"


def _bodies(n: int) -> dict[str, Spec]:
    out = {}
    for i in range(1, n + 1):
        out[f"mass.m{i}"] = Spec("mass", description=f"mass of body {i}")
        out[f"inertia.J{i}"] = Spec("inertia", "inertia", description=f"inertia of body {i} "
                                    "about its CM, own axes")
    return out


def _geometry(*names: str) -> dict[str, Spec]:
    return {f"geometry.{n}": Spec("length", V3, "any", "position vector") for n in names}


def _structural(section: str, rotational: bool = True) -> dict[str, Spec]:
    """A structural interface whose stiffness scales with the square of its frequency."""
    out = {
        f"{section}.K_per_hz2": Spec("stiffness_per_hz2", V3, description="per-isolator "
                                     "translational stiffness per Hz^2 (4 isolators)"),
        f"{section}.D_per_hz": Spec("damping_per_hz", V3, description="per-isolator "
                                    "translational damping per Hz"),
        f"{section}.f_translational": Spec("frequency", description="translational "
                                           "interface frequency"),
    }
    if rotational:
        out |= {
            f"{section}.k_per_hz2": Spec("rot_stiffness_per_hz2", V3,
                                         description="rotational stiffness per Hz^2"),
            f"{section}.d_per_hz": Spec("rot_damping_per_hz", V3,
                                        description="rotational damping per Hz"),
            f"{section}.f_rotational": Spec("frequency", description="rotational interface "
                                            "frequency"),
        }
    return out


def _rotational_only(section: str) -> dict[str, Spec]:
    return {
        f"{section}.k_per_hz2": Spec("rot_stiffness_per_hz2", V3,
                                     description="rotational stiffness per Hz^2"),
        f"{section}.d_per_hz": Spec("rot_damping_per_hz", V3,
                                    description="rotational damping per Hz"),
        f"{section}.f_rotational": Spec("frequency", description="interface frequency"),
    }


def _isolators(section: str) -> dict[str, Spec]:
    """A suspension of four isolators at (+-ax, +-ay, 0) from its centre of elasticity."""
    return {
        f"{section}.K": Spec("stiffness", V3, description="per-isolator stiffness"),
        f"{section}.D": Spec("damping", V3, "nonnegative", "per-isolator damping"),
        f"{section}.offsets": Spec("length", "vec2", "nonnegative",
                                   "isolator offsets a_x, a_y from the centre of elasticity"),
    }


def _gains(section: str) -> dict[str, Spec]:
    return {
        f"{section}.K_R": Spec("rate_gain", V3, description="rate gain per axis"),
        f"{section}.K_P": Spec("position_gain", V3, description="position gain per axis"),
        f"{section}.K_I": Spec("integral_gain", V3, "nonnegative", "integral gain per axis"),
    }


_GIMBAL_GEOMETRY = _geometry("R11", "R120", "R230", "R340", "RE20", "RE30", "RE40",
                             "r1", "r2", "r3", "r4")
_POINTING = {"pointing.look_angle": Spec("angle", rule="angle", description="telescope look "
                                         "angle from the orbiter z axis, about body-4 y")}

SCHEMAS: dict[str, dict[str, Spec]] = {
    "ips-iog": _bodies(6) | _GIMBAL_GEOMETRY | _structural("interface_12")
    | _structural("interface_23") | _isolators("suspension_34")
    | _rotational_only("interface_56") | _POINTING,
    "ips-sepb": _bodies(6) | _GIMBAL_GEOMETRY | _structural("interface_12")
    | _structural("interface_23") | _structural("interface_34", rotational=False)
    | {"interface_34.offsets": Spec("length", "vec2", "nonnegative", "isolator offsets")}
    | _rotational_only("interface_56") | _POINTING,
    "ips-fp": _bodies(3) | _geometry("R11", "R120", "R230", "RE20", "RE30")
    | _isolators("suspension_12") | _structural("interface_23")
    | {f"hardware.{k}": Spec("mass", description=d) for k, d in (
        ("suspension", "pallet suspension, 4 corners"),
        ("retention", "retention system, 5 mechanisms"),
        ("cmg_rack", "CMG mounting rack"), ("cmgs", "four double-gimbal CMGs"),
        ("cmg_electronics", "CMG electronics, 2 boxes"))},
    "two-body": _bodies(2) | _geometry("r1", "RE1", "r2") | _isolators("suspension")
    | _gains("control"),
    "calibration": {
        "gyro.freq": Spec("frequency", description="rate-gyro natural frequency (eq 122)"),
        "gyro.damping": Spec("dimensionless", rule="damping_ratio",
                             description="rate-gyro damping ratio"),
        "torquer.freq": Spec("frequency", description="gimbal-torquer corner 1/(2 pi tau)"),
        "cmg.freq": Spec("frequency", description="CMG actuator natural frequency (eq 123)"),
        "cmg.damping": Spec("dimensionless", rule="damping_ratio",
                            description="CMG actuator damping ratio"),
        "crew.amplitude": Spec("force", description="crew-force peak B (Fig 3-1, lost)"),
        "crew.pulse_interval": Spec("time", description="crew-force triangle duration a"),
    },
    "slewing": _bodies(3) | _geometry("R11", "R120", "RE20", "r1", "r2")
    | _isolators("suspension_12") | _gains("control")
    | {
        "slewing_telescope.m3": Spec("mass", description="gimbal + slewing telescope mass"),
        "slewing_telescope.J3": Spec("inertia", "inertia", description="gimbal + slewing "
                                     "telescope inertia"),
        "slewing_telescope.J_tel": Spec("inertia", "inertia", description="slewing telescope "
                                        "inertia about its own CM (Table 5-1)"),
        "slewing_telescope.m_tel": Spec("mass", description="slewing telescope mass"),
        "slewing_telescope.r2": Spec("length", V3, "any", "hinge to body-3 CM"),
    } | _gains("slewing_control"),
}


@relation("slewing", "gimbal + slewing telescope mass >= slewing telescope mass")
def _slewing_masses(values):
    if values["slewing_telescope.m3"] < values["slewing_telescope.m_tel"]:
        return "slewing_telescope.m3", "gimbal + telescope mass is below the telescope mass"
    return None
