"""System weights of the three IPS options (seed 000 Table 6-1), from their parameter sets.

IOG and SEPB: the gimbal hardware is the pedestal/base plus the inner gimbal
(bodies 4 and 5). Floated Pallet: suspension, retention, CMG rack, CMGs and
electronics, listed in the ``[hardware]`` table of its parameter file.
"""

from __future__ import annotations

from arcsec.plants.params import ParamSet


def system_weight_kg(p: ParamSet) -> dict[str, float]:
    """Weight items and their ``total`` for an ``ips-*`` parameter set.

    Parameters
    ----------
    p : ParamSet
        An ``ips-*`` parameter set.

    Returns
    -------
    dict of str to float
        Table 6-1 weight items and ``total``, kg.

    Raises
    ------
    ValueError
        If the set's kind has no Table 6-1 weight.
    """
    if p.kind in ("ips-iog", "ips-sepb"):
        items = {"pedestal": p["mass.m4"], "inner_gimbal": p["mass.m5"]}
    elif p.kind == "ips-fp":
        items = {k.split(".", 1)[1]: p[k] for k in p if k.startswith("hardware.")}
    else:
        raise ValueError(f"{p.path}: kind '{p.kind}' has no Table 6-1 weight")
    return items | {"total": sum(items.values())}
