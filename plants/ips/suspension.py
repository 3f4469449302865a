"""The IOG suspension in use and its scaled variants as parameter overrides."""

from __future__ import annotations

import numpy as np


def suspension(factor: float, offset_divisor: float = 1.0) -> dict[str, str]:
    """Overrides for the IOG suspension in use scaled by ``factor`` at constant damping ratio.

    The nominal isolators are those of the IOG parameter file in use (Table 2-1
    for the built-in file, or a ``--params`` replacement), so a user's
    suspension is scaled, not the seed's.

    Parameters
    ----------
    factor : float
        Stiffness factor on the nominal isolators (damping scales as its square root).
    offset_divisor : float, optional
        The isolator offsets are the nominal ones divided by this (1: unchanged).

    Returns
    -------
    dict of str to str
        ``suspension_34.K`` (N/m), ``suspension_34.D`` (N*s/m) and
        ``suspension_34.offsets`` (m) as value strings with units.

    Examples
    --------
    >>> suspension(0.05)["suspension_34.K"]
    '[125.0, 125.0, 125.0] N/m'
    """
    from arcsec.plants.registry import plant_params

    p = plant_params("iog")
    k = p["suspension_34.K"] * factor
    d = p["suspension_34.D"] * np.sqrt(factor)
    a = p["suspension_34.offsets"] / offset_divisor
    return {"suspension_34.K": f"[{k[0]}, {k[1]}, {k[2]}] N/m",
            "suspension_34.D": f"[{d[0]}, {d[1]}, {d[2]}] N*s/m",
            "suspension_34.offsets": f"[{a[0]}, {a[1]}] m"}
