"""The IOG two-body stability model (seed 000 section 3.1.4, Fig 3-7, Table 3-1).

Body 1 is the IOG pedestal, suspended on four isolators from an inertial base
(the orbiter and pallet, whose mass and inertia ratios justify grounding them).
Body 2 is the inner gimbal plus telescope, hinged to the pedestal at ``r1``
with its CM at ``r2`` from the hinge. All axes are pedestal axes, at the 90 deg
look angle of Table 3-1.

Inputs: ``hinge_T*`` (N*m; +on body 2, -on body 1). Outputs: angles and rates of
both bodies (``pedestal_*``, ``telescope_*``) and the pedestal CM translation
``pedestal_cm_d*`` (m), the seed's epsilon.
"""

from __future__ import annotations

import numpy as np

from arcsec.design.gains import PIDGains
from arcsec.design.loops import LoopChannel, PointingLoop
from arcsec.plants.ips.six_body import _isolator_offsets
from arcsec.plants.multibody import GROUND, Assembly
from arcsec.plants.params import ParamSet
from arcsec.plants.second_order import SecondOrderModel


def build_two_body(p: ParamSet) -> SecondOrderModel:
    """Assemble the two-body model from a ``two-body`` parameter set.

    Parameters
    ----------
    p : ParamSet
        A ``two-body`` parameter set (SI after unit conversion).

    Returns
    -------
    SecondOrderModel
        The two-body IOG model.

    Raises
    ------
    ValueError
        If the set is not of kind ``two-body``.
    """
    if p.kind != "two-body":
        raise ValueError(f"{p.path}: kind '{p.kind}' is not the two-body model")
    asm = Assembly("iog-two-body")
    c1 = np.zeros(3)
    hinge = c1 + p["geometry.r1"]
    c2 = hinge + p["geometry.r2"]
    asm.add_body("pedestal", p["mass.m1"], p["inertia.J1"], c1)
    asm.add_body("telescope", p["mass.m2"], p["inertia.J2"], c2)
    asm.add_isolator_set("suspension", GROUND, "pedestal", c1 + p["geometry.RE1"],
                         _isolator_offsets(*p["suspension.offsets"]),
                         K=p["suspension.K"], D=p["suspension.D"])
    asm.add_hinge("hinge", "pedestal", "telescope", hinge)
    asm.add_torque_input("hinge", "telescope", reaction="pedestal")
    asm.add_angle_outputs("pedestal", "pedestal")
    asm.add_angle_outputs("telescope", "telescope")
    asm.add_point_outputs("pedestal_cm", "pedestal", c1)
    return asm.assemble()


def rate_loop(p: ParamSet, integral: bool = True) -> PointingLoop:
    """The Table 3-1 PID loop of the two-body model: telescope rates to hinge torques.

    Parameters
    ----------
    p : ParamSet
        A ``two-body`` parameter set; its ``control.K_R`` (N*m*s/rad), ``control.K_P``
        (N*m/rad) and ``control.K_I`` (N*m/(rad*s)) give the gains per axis.
    integral : bool, optional
        Keep the integral gain (False sets K_I to 0).

    Returns
    -------
    PointingLoop
        Three ideal channels from ``telescope_omega_<ax>`` (rad/s) to ``hinge_T<ax>`` (N*m).
    """
    return PointingLoop(tuple(
        LoopChannel(f"telescope_omega_{a}", f"hinge_T{a}",
                    PIDGains(p["control.K_R"][i], p["control.K_P"][i],
                             p["control.K_I"][i] if integral else 0.0))
        for i, a in enumerate("xyz")))
