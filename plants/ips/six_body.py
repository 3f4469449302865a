"""The Spacelab Instrument Pointing System options as configurations of one model.

Bodies (seed 000 section 2.1): 1 orbiter, 2 and 3 pallet, 4 gimbal pedestal/base,
5 inner gimbal, 6 telescope. The Inside-Out Gimbal (IOG) and the Standard
Experiment Pointing Base (SEPB) use all six; the Floated Pallet (FP) uses
bodies 1-3 (its bodies 4-6 are inactive, seed L1492-1526).

Connections:
    1-2, 2-3  structural interfaces (4 isolators at the centre of elasticity plus a
              rotational spring), or for the FP the 1-2 floated-pallet suspension;
    3-4       IOG suspension (4 soft isolators) or SEPB hard mount;
    4-5       the hinge (gimbal): translation rigid, rotation free, torque port;
    5-6       telescope interface: translation rigid, rotational spring-damper.

The system CM translation is removed (seed eq 7). Geometry follows seed Fig 2-3:
``c2 = c1 + R120``, ``c3 = c2 + R230``, ``c4 = c3 + R340``, hinge ``= c4 + r1``,
and ``r2``, ``r3``, ``r4`` (body-5 axes) chain to the gimbal CM, the interface and
the telescope CM. The look angle rotates bodies 5 and 6 about the body-4 y axis.

Inputs: ``crew_F*`` (N, orbiter axes, at R11), ``crew_T*`` (N*m, on the orbiter),
``hinge_T*`` (N*m, body-5 axes, +on 5 / -on 4), ``cmg2_T*`` and ``cmg3_T*``
(N*m, pallet CMG torque on body 2 or 3).
Outputs: ``<body>_theta_*`` (rad) and ``<body>_omega_*`` (rad/s) in body axes,
``hinge_d*`` (m), ``iso34_<k>_d*`` or ``iso12_<k>_d*`` isolator elongations (m),
and ``los_theta_x``, ``los_theta_y`` (rad): the telescope line-of-sight error about
the two axes normal to the optical axis (body-6 z). For the FP the line of sight
is that of an instrument fixed to body 3 looking along its z axis.
"""

from __future__ import annotations

import numpy as np

from arcsec.plants.multibody import Assembly, rotation
from arcsec.plants.params import ParamSet
from arcsec.plants.second_order import SecondOrderModel

BODY_NAMES = ("orbiter", "pallet_a", "pallet_b", "pedestal", "gimbal", "telescope")


def _isolator_offsets(ax: float, ay: float) -> np.ndarray:
    return np.array([[ax, ay, 0.0], [-ax, ay, 0.0], [-ax, -ay, 0.0], [ax, -ay, 0.0]])


def _structural(asm: Assembly, p: ParamSet, sec: str, a: str, b: str, center) -> None:
    """Structural interface: 4 isolators at the centre of elasticity + rotational spring."""
    fT = p[f"{sec}.f_translational"]
    asm.add_isolator_set(sec, a, b, center, np.zeros((4, 3)),
                         K=p[f"{sec}.K_per_hz2"] * fT**2, D=p[f"{sec}.D_per_hz"] * fT)
    if f"{sec}.k_per_hz2" in p:
        fR = p[f"{sec}.f_rotational"]
        asm.add_rotational_spring(sec, a, b, k=p[f"{sec}.k_per_hz2"] * fR**2,
                                  d=p[f"{sec}.d_per_hz"] * fR)


def _suspension(asm: Assembly, p: ParamSet, sec: str, a: str, b: str, center,
                label: str, offsets_key: str | None = None, scale_key: str | None = None):
    """Four isolators at (+-ax, +-ay, 0) from ``center`` with elongation outputs."""
    offsets = _isolator_offsets(*p[offsets_key or f"{sec}.offsets"])
    if scale_key:
        f = p[scale_key]
        K, D = p[f"{sec}.K_per_hz2"] * f**2, p[f"{sec}.D_per_hz"] * f
    else:
        K, D = p[f"{sec}.K"], p[f"{sec}.D"]
    asm.add_isolator_set(sec, a, b, center, offsets, K=K, D=D)
    for k, off in enumerate(offsets, start=1):
        asm.add_point_outputs(f"{label}_{k}", b, np.asarray(center) + off, relative_to=a)


def _add_pallet(asm: Assembly, p: ParamSet) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bodies 1-3 and the 2-3 interface; returns the CM positions c1, c2, c3 (m)."""
    c1 = np.zeros(3)
    c2 = c1 + p["geometry.R120"]
    c3 = c2 + p["geometry.R230"]
    for name, c, i in zip(BODY_NAMES[:3], (c1, c2, c3), (1, 2, 3), strict=True):
        asm.add_body(name, p[f"mass.m{i}"], p[f"inertia.J{i}"], c)
    _structural(asm, p, "interface_23", "pallet_a", "pallet_b", c3 + p["geometry.RE30"])
    asm.add_force_input("crew", "orbiter", c1 + p["geometry.R11"])
    asm.add_torque_input("crew", "orbiter")
    asm.add_torque_input("cmg2", "pallet_a")
    asm.add_torque_input("cmg3", "pallet_b")
    return c1, c2, c3


def look_angle_dcm(look_angle_rad: float) -> np.ndarray:
    """DCM from body-5/6 axes to body-4 axes (seed 4T5) for a look angle about y.

    Parameters
    ----------
    look_angle_rad : float
        Look angle, rad.

    Returns
    -------
    numpy.ndarray
        3 x 3 DCM.
    """
    return rotation("y", look_angle_rad)


def build_gimbal_system(p: ParamSet) -> SecondOrderModel:
    """Six-body IOG (``ips-iog``) or SEPB (``ips-sepb``) model from validated parameters.

    Parameters
    ----------
    p : ParamSet
        An ``ips-iog`` or ``ips-sepb`` parameter set (SI after unit conversion).

    Returns
    -------
    SecondOrderModel
        The six-body model.

    Raises
    ------
    ValueError
        If the set is of another kind.
    """
    if p.kind not in ("ips-iog", "ips-sepb"):
        raise ValueError(f"{p.path}: kind '{p.kind}' is not a gimbal system (ips-iog, ips-sepb)")
    asm = Assembly(p.kind.removeprefix("ips-"))
    c1, c2, c3 = _add_pallet(asm, p)
    c4 = c3 + p["geometry.R340"]
    C = look_angle_dcm(p["pointing.look_angle"])
    hinge = c4 + p["geometry.r1"]
    c5 = hinge + C @ p["geometry.r2"]
    interface = c5 + C @ p["geometry.r3"]
    c6 = interface + C @ p["geometry.r4"]
    asm.add_body("pedestal", p["mass.m4"], p["inertia.J4"], c4)
    asm.add_body("gimbal", p["mass.m5"], p["inertia.J5"], c5, C)
    asm.add_body("telescope", p["mass.m6"], p["inertia.J6"], c6, C)

    _structural(asm, p, "interface_12", "orbiter", "pallet_a", c2 + p["geometry.RE20"])
    e34 = c4 + p["geometry.RE40"]
    if p.kind == "ips-iog":
        _suspension(asm, p, "suspension_34", "pallet_b", "pedestal", e34, "iso34")
    else:
        _suspension(asm, p, "interface_34", "pallet_b", "pedestal", e34, "iso34",
                    scale_key="interface_34.f_translational")
    asm.add_hinge("hinge", "pedestal", "gimbal", hinge)
    f56 = p["interface_56.f_rotational"]
    asm.add_compliant_interface("interface_56", "gimbal", "telescope", interface,
                                k=p["interface_56.k_per_hz2"] * f56**2,
                                d=p["interface_56.d_per_hz"] * f56, frame=C)
    asm.add_torque_input("hinge", "gimbal", frame=C, reaction="pedestal")
    asm.fix_center_of_mass(prefer="orbiter")

    for name, frame in zip(BODY_NAMES, (None, None, None, None, C, C), strict=True):
        asm.add_angle_outputs(name, name, frame)
    asm.add_point_outputs("hinge", "pedestal", hinge)
    asm.add_angle_outputs("los", "telescope", C, axes="xy", rates=False)
    return asm.assemble()


def build_floated_pallet(p: ParamSet) -> SecondOrderModel:
    """Floated Pallet (``ips-fp``): orbiter and the two pallet bodies on the 1-2 suspension.

    Parameters
    ----------
    p : ParamSet
        An ``ips-fp`` parameter set (SI after unit conversion).

    Returns
    -------
    SecondOrderModel
        The Floated Pallet model.

    Raises
    ------
    ValueError
        If the set is of another kind.
    """
    if p.kind != "ips-fp":
        raise ValueError(f"{p.path}: kind '{p.kind}' is not the floated pallet (ips-fp)")
    asm = Assembly("fp")
    c1, c2, c3 = _add_pallet(asm, p)
    _suspension(asm, p, "suspension_12", "orbiter", "pallet_a", c2 + p["geometry.RE20"],
                "iso12")
    asm.fix_center_of_mass(prefer="orbiter")
    for name in BODY_NAMES[:3]:
        asm.add_angle_outputs(name, name)
    asm.add_angle_outputs("los", "pallet_b", axes="xy", rates=False)
    return asm.assemble()
