"""Study: IOG two-body stability model at 90 deg look angle (seed 000 section 3.1.4, H7).

Closes the Table 3-1 rate + position + integral loop (ideal sensor and actuator,
gyros on the telescope) around the assembled two-body plant, factors the
characteristic equation into the seed's brackets (eq 44) from the closed-loop
matrix, and repeats the seed's parametric findings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.optimize

from arcsec.design.loops import (
    closed_loop_matrices,
    free_eigenvalue_count,
)
from arcsec.design.lti import flexible_eigenvalues
from arcsec.design.routh import routh_array
from arcsec.design.structure import block_containing, coupled_sets, triangular_blocks
from arcsec.plants.ips.two_body import build_two_body, rate_loop
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import DEVIATES, SeedComparison, StudyResult, config_dict

NAME = "iog-two-body-stability"
TITLE = "IOG two-body stability model at 90 deg look angle (section 3.1.4)"
REPRODUCES = ("seed000:H7", "seed000:Table 3-1")


@dataclass(frozen=True)
class Config:
    stiffness_factors: tuple[float, ...] = (0.05, 0.5, 0.8, 0.9, 1.0, 2.0, 5.0, 10.0, 12.0, 15.0)
    damping_factors: tuple[float, ...] = (1.0, 1.2, 1.5, 2.0)


def _abscissa(model, loop) -> tuple[float, np.ndarray]:
    """Largest real part of the closed-loop roots (1/s, free modes removed) and the roots."""
    plant = model.to_statespace()
    A = closed_loop_matrices(plant, loop)[0]
    lam = flexible_eigenvalues(np.linalg.eigvals(A), free_eigenvalue_count(plant, loop), A)
    return float(lam.real.max()), lam


def _set_abscissae(model, loop) -> dict[str, float]:
    """Largest real part per decoupled set (set 1: telescope pitch, set 2: telescope yaw)."""
    A = closed_loop_matrices(model.to_statespace(), loop)[0]
    names = list(model.states) + [f"ctrl{i}" for i in range(A.shape[0] - len(model.states))]
    sets = coupled_sets(A, names)
    out = {}
    for label, state in (("set 1", "telescope_ry_dot"), ("set 2", "telescope_rz_dot")):
        lam = block_containing(sets, state).eigenvalues
        lam = lam[np.abs(lam) > 1e-9]
        out[label] = float(lam.real.max())
    return out


def _variant(model, k_factor: float, d_factor: float):
    """Suspension stiffness x k_factor at constant damping ratio, then damping x d_factor."""
    return model.scaled("suspension", k_factor, np.sqrt(k_factor) * d_factor)


def _stability_map(table: pd.DataFrame):
    """Map of the largest real part (1/s) over (stiffness factor, damping factor)."""
    import matplotlib.pyplot as plt

    from arcsec.studies.framework.figures import (
        figure_svg,  # noqa: F401 - sets the Agg backend and SVG salt
    )

    grid = table.pivot(index="damping_factor", columns="stiffness_factor",
                       values="set1_max_re_per_s").combine(
        table.pivot(index="damping_factor", columns="stiffness_factor",
                    values="set2_max_re_per_s"), np.maximum)
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    mesh = ax.pcolormesh(range(grid.shape[1]), range(grid.shape[0]), grid.to_numpy(),
                         cmap="RdBu_r", vmin=-0.1, vmax=0.1, shading="nearest")
    ax.contour(range(grid.shape[1]), range(grid.shape[0]), grid.to_numpy(), levels=[0.0],
               colors="k")
    ax.set_xticks(range(grid.shape[1]), [f"{v:g}" for v in grid.columns])
    ax.set_yticks(range(grid.shape[0]), [f"{v:g}" for v in grid.index])
    ax.set_xlabel("suspension stiffness factor")
    ax.set_ylabel("damping factor")
    ax.set_title("Two-body stability map: max Re (1/s), black = neutral", fontsize=10)
    fig.colorbar(mesh, ax=ax)
    fig.tight_layout()
    return fig


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    p = plant_params("iog-two-body")
    model = build_two_body(p)
    loop = rate_loop(p)
    A = closed_loop_matrices(model.to_statespace(), loop)[0]
    names = list(model.states) + [f"ctrl{i}" for i in range(A.shape[0] - len(model.states))]
    blocks = triangular_blocks(A, names)
    brackets = {}
    for label, state, coords in (("bracket 1", "pedestal_ry", ["pedestal_ry", "pedestal_x"]),
                                 ("bracket 2", "pedestal_z", ["telescope_ry", "pedestal_z"])):
        idx = [model.coords.index(c) for c in coords]
        lead = np.linalg.det(model.M[np.ix_(idx, idx)])
        brackets[label] = (lead * block_containing(blocks, state).monic_poly,
                           block_containing(blocks, state).eigenvalues)
    seed_polys = {"bracket 1": [2.18e5, 1.894e6, 1.774e7, 1.338e6, 6.25e6],
                  "bracket 2": [7.77e6, 6.882e7, 3.352e8, 5.902e8, 8.185e8, 1.105e9]}
    rows = []
    for label, (poly, _) in brackets.items():
        for power, (seed, ours) in enumerate(zip(seed_polys[label], poly, strict=True)):
            deg = len(poly) - 1 - power
            rows.append({"bracket": label, "power": deg, "seed": seed, "ours": ours})
            result.comparisons.append(SeedComparison(
                f"eq (44) {label}, s^{deg} coefficient", seed, float(ours), "SI", 2e-3,
                "eq (44), L3091-3100", "three significant figures, as printed"))
    for label, (poly, _) in brackets.items():
        routh = routh_array(poly)
        first = [row[0] for row in routh.array]
        result.add_table(f"routh_{label.replace(' ', '')}", f"Routh array first column of eq (44) "
                         f"{label} (SI; {routh.n_rhp} right-half-plane roots)", pd.DataFrame(
                             {"power": range(len(first) - 1, -1, -1), "first_column": first}))
        result.notes.append(f"Routh: eq (44) {label} has {routh.n_rhp} right-half-plane roots "
                            f"(sign changes in the first column).")
    result.add_table("eq44", "Eq (44) characteristic brackets from the assembled closed loop "
                     "(leading coefficient = det of the mass sub-block)", pd.DataFrame(rows))

    _, lam = _abscissa(model, loop)
    for seed, label in ((0.0184 + 1.621j, "unstable pair"), (-2.0 + 0j, "real root"),
                        (-0.0189 + 0.596j, "set-1 slow pair"),
                        (-4.325 + 7.874j, "set-1 fast pair")):
        nearest = lam[np.argmin(np.abs(lam - seed))]
        for part, s, o in (("Re", seed.real, nearest.real), ("Im", seed.imag, nearest.imag)):
            if s == 0:
                continue
            result.comparisons.append(SeedComparison(
                f"H7 {label} {part}", s, float(o), "1/s", 0.02 if part == "Re" else 2e-3,
                "L3093-3119", "Re printed to 3 figures (0.0184 vs 0.0186 exact)"))
    result.add_table("roots", "Closed-loop roots of the two-body model (rad/s), free modes "
                     "removed", pd.DataFrame({"re": lam.real, "im": lam.imag}).sort_values(
                         ["re", "im"]).reset_index(drop=True))

    sweep = []
    for kf in config.stiffness_factors:
        for df in config.damping_factors:
            a = _set_abscissae(_variant(model, kf, df), loop)
            sweep.append({"case": "", "stiffness_factor": kf, "damping_factor": df,
                          "set1_max_re_per_s": a["set 1"], "set2_max_re_per_s": a["set 2"],
                          "set1_stable": a["set 1"] < 0, "all_stable": max(a.values()) < 0})
    a = _set_abscissae(model, rate_loop(p, integral=False))
    sweep.append({"case": "K_I = 0", "stiffness_factor": 1.0, "damping_factor": 1.0,
                  "set1_max_re_per_s": a["set 1"], "set2_max_re_per_s": a["set 2"],
                  "set1_stable": a["set 1"] < 0, "all_stable": max(a.values()) < 0})
    table = pd.DataFrame(sweep)
    result.add_table("parametric", "Parametric findings: max real part of the closed-loop "
                     "roots per decoupled set (1/s); stiffness at constant damping ratio", table)
    result.figures["stability_map"] = _stability_map(table[table.case == ""])

    set1 = _first_crossing(lambda k: _set_abscissae(_variant(model, k, 1.0), loop)["set 1"],
                           rising=False)
    set2 = _first_crossing(lambda k: _set_abscissae(_variant(model, k, 1.0), loop)["set 2"],
                           rising=True)
    if set1 is not None:
        result.comparisons.append(SeedComparison(
            "set-1 stiffness factor that restores stability", 15.0, set1, "x nominal", 0.05,
            "L3129-3139", "the seed says 'approximately x15'; the exact set-1 crossing is lower "
            "(the reference found x11-12 too)", status=DEVIATES))
    result.notes.append(_parametric_note(table, set1, set2))
    return result


def _first_crossing(abscissa, rising: bool, lo: float = 1.0, hi: float = 100.0,
                    n_grid: int = 41) -> float | None:
    """Least stiffness factor in ``(lo, hi]`` where ``abscissa`` (1/s) changes sign, or None.

    ``rising``: from stable (< 0) to unstable; otherwise from unstable to stable.
    A log grid brackets the first sign change; Brent's method refines it to 1e-9.
    """
    grid = np.geomspace(lo, hi, n_grid)
    values = [abscissa(k) for k in grid]
    for i in range(n_grid - 1):
        v0, v1 = values[i], values[i + 1]
        if (v0 < 0 <= v1) if rising else (v0 >= 0 > v1):
            return float(scipy.optimize.brentq(abscissa, grid[i], grid[i + 1], xtol=1e-9))
    return None


def _parametric_note(table: pd.DataFrame, set1: float | None, set2: float | None) -> str:
    """The parametric findings in words, read from the table and the two crossings."""
    def state(stiffness: float, damping: float, column: str = "set1_stable") -> str:
        row = table[(table.case == "") & (table.stiffness_factor == stiffness)
                    & (table.damping_factor == damping)]
        return "not computed" if row.empty else ("stable" if row.iloc[0][column] else "unstable")

    no_integral = table[table.case == "K_I = 0"].iloc[0]
    words = [f"set 1 with K x0.8 {state(0.8, 1.0)}, K x0.9 {state(0.9, 1.0)}, "
             f"D x1.5 {state(1.0, 1.5)}, K_I = 0 "
             f"{'stable' if no_integral.set1_stable else 'unstable'} (the seed, L3129-3139: "
             "stable, unstable, stable, stable)"]
    words.append("set 1 regains stability above " + (f"x{set1:.3f} nominal stiffness"
                                                      if set1 is not None else
                                                      "no stiffness factor up to x100"))
    words.append("set 2 (telescope yaw with pedestal roll and y translation, which the seed "
                 "did not analyse) " + (f"goes unstable above x{set2:.3f} nominal stiffness"
                                        if set2 is not None else
                                        "stays stable up to x100 nominal stiffness"))
    return "Parametric findings: " + "; ".join(words) + "."
