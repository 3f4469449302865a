"""The IOG suspension (Table 2-1) and its scaled variants as parameter overrides."""

from __future__ import annotations

import numpy as np

K_NOMINAL = 2.5e3     # N/m per isolator, Table 2-1
D_NOMINAL = 2.68e2    # N s/m per isolator, Table 2-1
A_NOMINAL = 0.25      # m, isolator offsets, Table 2-1


def suspension(factor: float, offsets_m: float = A_NOMINAL) -> dict[str, str]:
    """Overrides for the IOG suspension scaled by ``factor`` at constant damping ratio.

    Parameters
    ----------
    factor : float
        Stiffness factor on the Table 2-1 isolators (damping scales as its square root).
    offsets_m : float, optional
        Isolator offsets, m.

    Returns
    -------
    dict of str to str
        ``suspension_34.K`` (N/m), ``suspension_34.D`` (N*s/m) and
        ``suspension_34.offsets`` (m) as value strings with units.
    """
    k, d = K_NOMINAL * factor, D_NOMINAL * np.sqrt(factor)
    return {"suspension_34.K": f"[{k}, {k}, {k}] N/m",
            "suspension_34.D": f"[{d}, {d}, {d}] N*s/m",
            "suspension_34.offsets": f"[{offsets_m}, {offsets_m}] m"}
