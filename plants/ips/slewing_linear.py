"""Small-angle linear form of the IOG three-body slewing model (seed 000 section 2.2).

Body 1 is the orbiter with the pallet, body 2 the IOG pedestal on its suspension
(1/20 of nominal stiffness), body 3 the inner gimbal with the telescope, hinged
at ``r1`` from the pedestal CM with its CM at ``r2`` from the hinge. The
nonlinear model of section 2.2 must reduce to this one at a small-angle
equilibrium.

Inputs: ``crew_F*`` (N) at R11 and ``crew_T*`` (N*m) on body 1, ``hinge_T*``
(N*m; +on body 3, -on body 2). Outputs: angles and rates of the three bodies,
``hinge_d*`` (m) and the isolator elongations ``iso12_<k>_d*`` (m).
"""

from __future__ import annotations

import numpy as np

from arcsec.plants.ips.six_body import _isolator_offsets
from arcsec.plants.multibody import Assembly
from arcsec.plants.params import ParamSet
from arcsec.plants.second_order import SecondOrderModel

TELESCOPES = ("baseline", "slewing")


def build_slewing_linear(p: ParamSet, telescope: str = "baseline") -> SecondOrderModel:
    """Assemble the linear three-body model with the ``baseline`` or ``slewing`` telescope.

    Parameters
    ----------
    p : ParamSet
        A slewing-model parameter set (SI after unit conversion).
    telescope : {"baseline", "slewing"}, optional
        Which telescope of the set to mount.

    Returns
    -------
    SecondOrderModel
        The linear three-body model.

    Raises
    ------
    ValueError
        If ``telescope`` is unknown or the set is not of the slewing kind.
    """
    if p.kind != "slewing":
        raise ValueError(f"{p.path}: kind '{p.kind}' is not the slewing model")
    if telescope not in TELESCOPES:
        raise ValueError(f"telescope must be one of {TELESCOPES}, got '{telescope}'")
    pre = "mass" if telescope == "baseline" else "slewing_telescope"
    m3 = p[f"{pre}.m3"]
    J3 = p["inertia.J3"] if telescope == "baseline" else p["slewing_telescope.J3"]
    r2 = p["geometry.r2"] if telescope == "baseline" else p["slewing_telescope.r2"]
    asm = Assembly(f"iog-slewing-{telescope}")
    c1 = np.zeros(3)
    c2 = c1 + p["geometry.R120"]
    hinge = c2 + p["geometry.r1"]
    c3 = hinge + r2
    asm.add_body("orbiter", p["mass.m1"], p["inertia.J1"], c1)
    asm.add_body("pedestal", p["mass.m2"], p["inertia.J2"], c2)
    asm.add_body("telescope", m3, J3, c3)
    e = c2 + p["geometry.RE20"]
    offsets = _isolator_offsets(*p["suspension_12.offsets"])
    asm.add_isolator_set("suspension_12", "orbiter", "pedestal", e, offsets,
                         K=p["suspension_12.K"], D=p["suspension_12.D"])
    asm.add_hinge("hinge", "pedestal", "telescope", hinge)
    asm.add_force_input("crew", "orbiter", c1 + p["geometry.R11"])
    asm.add_torque_input("crew", "orbiter")
    asm.add_torque_input("hinge", "telescope", reaction="pedestal")
    asm.fix_center_of_mass(prefer="orbiter")
    for name in ("orbiter", "pedestal", "telescope"):
        asm.add_angle_outputs(name, name)
    asm.add_point_outputs("hinge", "pedestal", hinge)
    for k, off in enumerate(offsets, start=1):
        asm.add_point_outputs(f"iso12_{k}", "pedestal", e + off, relative_to="orbiter")
    return asm.assemble()
