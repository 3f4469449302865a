"""Study: the calibration tested, not only fitted (leave-one-out, intervals, sensitivities).

The ``calibration`` study fits the gyro, torquer and CMG frequencies (log Hz,
damping ratios fixed) to nine residuals: the rigid H2, H3, H9 (two cases)
and H10 peaks as ratios to H1, and four Table 4-1 neutral interface
frequencies (:mod:`arcsec.studies.ips.calibration_fit`). B is then set exactly
by H1. This study reads that fit (``DEPENDS``) and asks how well the model
predicts what it was not tuned on.

* **Leave-one-out.** For each held-out target the constants are refitted
  without it (the same ``least_squares`` fit, from the full optimum, at most
  ``max_evaluations`` evaluations) and the target is predicted; the prediction
  error is its residual at the refitted constants (log units; exp(e) - 1 is
  the relative error). Refits cost about 10-40 s each, so by default only the
  targets with leverage are refitted: the four Table 4-1 rows. Every target
  also gets the linearised leave-one-out error ``r_i / (1 - h_ii)`` (``h`` the
  hat matrix of the Jacobian over the constants not at a bound), exact for a
  linear least-squares model; for the rigid targets ``h_ii`` is near 0 and the
  prediction equals the fitted residual. H1 cannot be held out of a fit it
  does not enter (it sets B); its row takes B from the other rigid targets
  instead (the geometric mean of seed/ours per newton).
* **Intervals.** ``cov = s^2 (J^T J)^-1`` at the optimum, ``J`` the residual
  Jacobian by central differences at the fit's own step (0.05 max(1, |log p|));
  two residual scales: ``s^2 = SSR / (m - n)`` over all nine residuals (the
  fit's own) and over the four Table 4-1 rows alone (the only residuals the
  constants move). When an individual 95 % interval leaves the fit bounds the
  constant is not identified alone; the eigen-directions of ``J^T J`` give the
  combinations that are, with their standard deviations, and the correlation
  matrix is reported.
* **Sensitivities.** Elasticities ``d log(result) / d log(parameter)`` of every
  target (rigid: its peak error at fixed B; Table 4-1: its neutral frequency)
  for the three fitted frequencies and the two fixed damping ratios, central
  differences at the same step; B enters every rigid peak with elasticity 1
  (the response is linear in it) and no neutral frequency.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from arcsec.plants.ips.loops import SensorActuator, calibrated
from arcsec.studies.framework.base import (
    DEVIATES,
    REPRODUCED,
    SeedComparison,
    StudyResult,
    config_dict,
)
from arcsec.studies.framework.deps import dependency
from arcsec.studies.ips.calibration_fit import (
    BOUNDS_HZ,
    RESIDUALS,
    TABLE_4_1_FITTED,
    TARGET,
    TARGETS,
    fit_constants,
    needed,
    residuals_of,
    target_quantities,
)
from arcsec.studies.ips.interface_rows import ROW

NAME = "calibration-validation"
TITLE = "Calibration validation: leave-one-out predictions, intervals and sensitivities"
REPRODUCES = ("seed000:H1", "seed000:H2", "seed000:H3", "seed000:H9", "seed000:H10",
              "seed000:Table 4-1")
DEPENDS = ("calibration",)

FREE = tuple(BOUNDS_HZ)
#: Parameters whose elasticities are reported: the fitted frequencies and the fixed dampings.
SENSITIVITY = FREE + ("gyro_damping", "cmg_damping")
#: The least_squares ``diff_step`` of the fit (relative, in log units).
DIFF_STEP = 0.05
_RIGID = tuple(t.item for t in TARGETS)
#: scipy least_squares status codes, as the table shows them.
_STATUS = {0: "evaluation limit", 1: "gtol", 2: "ftol", 3: "xtol", 4: "ftol and xtol"}


@dataclass(frozen=True)
class Config:
    #: Targets refitted without themselves (the others get the linearised prediction only).
    refit_targets: tuple[str, ...] = field(default=TABLE_4_1_FITTED,
                                           metadata={"choices": RESIDUALS})
    #: Function evaluations per leave-one-out refit (least_squares max_nfev).
    max_evaluations: int = 12


class Memo:
    """:data:`~calibration_fit.Quantities` that computes each (constants, target) once."""

    def __init__(self):
        self._values: dict[tuple[SensorActuator, str], float] = {}

    def __call__(self, sa: SensorActuator, names: Sequence[str]) -> dict[str, float]:
        todo = [n for n in names if (sa, n) not in self._values]
        if todo:
            self._values.update({(sa, n): v for n, v in target_quantities(sa, todo).items()})
        return {n: self._values[(sa, n)] for n in names}


def step(x: float) -> float:
    """The fit's finite-difference step at ``x`` (log units): ``0.05 max(1, |x|)``."""
    return DIFF_STEP * max(1.0, abs(x))


def log_results(q: dict[str, float]) -> dict[str, float]:
    """log peak per newton of rigid targets, log frequency ratio of rows (the elasticity basis)."""
    return {n: (math.log(v) if n in TARGET else v) for n, v in q.items()}


def elasticities(start: SensorActuator, names: Sequence[str], params: Sequence[str],
                 quantities) -> pd.DataFrame:
    """``d log(result) / d log(param)`` by central differences; rows ``names``, cols ``params``."""
    cols = {}
    for k in params:
        x = float(np.log(getattr(start, k)))
        h = step(x)
        up, down = (log_results(quantities(
            dataclasses.replace(start, **{k: float(np.exp(x + s))}), names)) for s in (h, -h))
        cols[k] = [(up[n] - down[n]) / (2 * h) for n in names]
    return pd.DataFrame(cols, index=list(names))


def residual_jacobian(elastic: pd.DataFrame, names: Sequence[str]) -> np.ndarray:
    """d residual / d log(constant): a rigid residual is its log peak minus H1's."""
    rows = [elastic.loc[n] - (elastic.loc["H1"] if n in TARGET else 0.0) for n in names]
    return np.array(rows, dtype=float)


def linearised_loo(J: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Leave-one-out residuals ``r_i / (1 - h_ii)`` and leverages ``h_ii`` of a linear fit."""
    Q, _ = np.linalg.qr(J)
    h = np.sum(Q ** 2, axis=1)
    return r / (1.0 - h), h


def leave_one_out(held: str, names: Sequence[str], start: SensorActuator,
                  free: Sequence[str] = FREE, max_evaluations: int = 12,
                  quantities=target_quantities) -> dict:
    """Refit ``free`` without ``held`` from ``start``; the held-out residual at the refit."""
    others = [n for n in names if n != held]
    sa, _, sol = fit_constants(max_evaluations, others, free, start, quantities)
    error = residuals_of(quantities(sa, needed([held])), [held])[held]
    return {"prediction_error": error, "nfev": int(sol.nfev), "status": int(sol.status),
            **{k: getattr(sa, k) for k in free}}


def intervals(J: np.ndarray, r: np.ndarray, x: np.ndarray, dof: int) -> dict:
    """Covariance, 95 % intervals and eigen-directions of a least-squares fit in log units."""
    s2 = float(r @ r / dof)
    JtJ = J.T @ J
    cov = s2 * np.linalg.inv(JtJ)
    sd = np.sqrt(np.diag(cov))
    w, v = np.linalg.eigh(JtJ)
    return {"s": math.sqrt(s2), "sd": sd, "lo": np.exp(x - 1.96 * sd),
            "hi": np.exp(x + 1.96 * sd), "corr": cov / np.outer(sd, sd),
            "directions": [(v[:, j] * np.sign(v[np.argmax(abs(v[:, j])), j]),
                            math.sqrt(s2 / w[j])) for j in range(len(w))]}


def _fitted_constants() -> SensorActuator:
    """The calibration study's fitted constants (its table 'fitted')."""
    fitted = dependency("calibration").tables["fitted"][1].set_index("constant").fitted
    return dataclasses.replace(calibrated(), gyro_hz=float(fitted["gyro frequency (Hz)"]),
                               torquer_hz=float(fitted["torquer corner (Hz)"]),
                               cmg_hz=float(fitted["CMG frequency (Hz)"]),
                               crew_amplitude_n=float(fitted["crew amplitude B (N)"]))


def _half_unit(value: float) -> float:
    """Half a unit in the last digit of ``value`` as printed (shortest repr), relative."""
    text = np.format_float_positional(value, trim="-")
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** -decimals / abs(value)


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    star = _fitted_constants()
    memo = Memo()
    names = RESIDUALS
    everything = _RIGID + TABLE_4_1_FITTED
    q0 = memo(star, everything)
    r0 = residuals_of(q0, names)
    x = np.log([getattr(star, k) for k in FREE])
    elastic = elasticities(star, everything, SENSITIVITY, memo)
    J = residual_jacobian(elastic[list(FREE)], names)
    r = np.array([r0[n] for n in names])

    # sensitivities
    table = elastic.copy()
    table.insert(0, "crew_amplitude_n", [1.0 if n in TARGET else 0.0 for n in everything])
    ranked = [sorted(table.columns, key=lambda c, n=n: -abs(table.loc[n, c]))[:2]
              for n in everything]
    table.insert(0, "result", ["peak error at fixed B" if n in TARGET else
                               "neutral interface frequency" for n in everything])
    table["most_sensitive"] = [a for a, _ in ranked]
    table["second"] = [b for _, b in ranked]
    result.add_table("elasticities", "Elasticities d log(result)/d log(parameter) at the "
                     "fitted constants (central differences at the fit's step 0.05 max(1, "
                     "|log p|)); B by linearity; the two most sensitive parameters",
                     table.reset_index(names="target"))

    # intervals
    at_bound = [bool(min(abs(x[i] - math.log(b)) for b in BOUNDS_HZ[k]) < 1e-3)
                for i, k in enumerate(FREE)]
    flex = [i for i, n in enumerate(names) if n not in TARGET]
    ci_rows, dir_rows, corr_rows = [], [], []
    scales = (("all 9 residuals, SSR/(9-3)", list(range(len(names)))),
              ("4 Table 4-1 rows, SSR/(4-3)", flex))
    for label, idx in scales:
        c = intervals(J[idx], r[idx], x, len(idx) - len(FREE))
        for i, k in enumerate(FREE):
            lo, hi = BOUNDS_HZ[k]
            ci_rows.append({"scale": label, "s_log": c["s"], "constant": k,
                            "fitted_hz": math.exp(x[i]), "sd_log": c["sd"][i],
                            "ci95_lo_hz": c["lo"][i], "ci95_hi_hz": c["hi"][i],
                            "within_fit_bounds": bool(c["lo"][i] >= lo and c["hi"][i] <= hi),
                            "at_bound": at_bound[i]})
            corr_rows.append({"scale": label, "constant": k,
                              **{f"corr_{kk}": c["corr"][i, j] for j, kk in enumerate(FREE)}})
        for vec, sd in c["directions"]:
            dir_rows.append({"scale": label, "sd_log": sd,
                             **{f"log_{k}": vec[i] for i, k in enumerate(FREE)}})
    ci = pd.DataFrame(ci_rows)
    directions = pd.DataFrame(dir_rows).sort_values(["scale", "sd_log"], kind="stable")
    result.add_table("intervals", "Fitted constants with 95 % intervals exp(log p +- 1.96 sd), "
                     "cov = s^2 (J^T J)^-1 at the optimum, at two residual scales s (log units)",
                     ci)
    result.add_table("correlation", "Correlation of the fitted log constants "
                     "(dimensionless), per residual scale",
                     pd.DataFrame(corr_rows))
    result.add_table("directions", "Eigen-directions of J^T J: combinations of log constants "
                     "(unit vectors) and their standard deviation (log units), best first",
                     directions.reset_index(drop=True))

    # leave-one-out
    free_cols = [i for i in range(len(FREE)) if not at_bound[i]]
    loo_lin, leverage = linearised_loo(J[:, free_cols], r)
    loo_rows = []
    for i, n in enumerate(names):
        row = {"target": n, "fitted_residual": r[i], "leverage": leverage[i],
               "loo_linearised": loo_lin[i], "loo_refit": math.nan, "refit_nfev": 0,
               "refit_status": "", **{f"refit_{k}": math.nan for k in FREE}}
        if n in config.refit_targets:
            loo = leave_one_out(n, names, star, FREE, config.max_evaluations, memo)
            row |= {"loo_refit": loo["prediction_error"], "refit_nfev": loo["nfev"],
                    "refit_status": _STATUS.get(loo["status"], str(loo["status"])),
                    **{f"refit_{k}": loo[k] for k in FREE}}
        loo_rows.append(row)
    log_b = float(np.mean([math.log(t.seed_arcsec / q0[t.item]) for t in TARGETS[1:]]))
    h1_error = math.log(q0["H1"] * math.exp(log_b) / TARGETS[0].seed_arcsec)
    loo_rows.append({"target": "H1", "fitted_residual": 0.0, "leverage": math.nan,
                     "loo_linearised": h1_error, "loo_refit": math.nan, "refit_nfev": 0,
                     "refit_status": "", **{f"refit_{k}": math.nan for k in FREE}})
    loo = pd.DataFrame(loo_rows)
    best = loo.loo_refit.where(loo.loo_refit.notna(), loo.loo_linearised)
    loo["prediction_error"] = best
    loo["relative_error"] = np.exp(best) - 1.0
    result.add_table("leave_one_out", "Leave-one-out: each target predicted by constants "
                     "fitted without it (log units; relative = exp - 1). loo_refit: a full "
                     "refit; loo_linearised: r/(1 - h) with leverage h; H1: B from the other "
                     "rigid targets", loo)

    for row in loo.itertuples():
        if row.target not in config.refit_targets or row.target in TARGET:
            continue
        seed_row = ROW[row.target]
        tol = _half_unit(seed_row.seed_hz)
        ours = seed_row.seed_hz * math.exp(row.loo_refit)
        ok = abs(ours / seed_row.seed_hz - 1) <= tol
        result.comparisons.append(SeedComparison(
            f"{row.target} neutral interface frequency predicted when held out of the fit",
            seed_row.seed_hz, ours, "Hz", tol, seed_row.source,
            "" if ok else f"held-out prediction (constants refitted without this row); its "
            f"residual in the full fit is {math.exp(row.fitted_residual) - 1:+.1%}: one set of "
            "constants is a compromise between the four rows",
            status=REPRODUCED if ok else DEVIATES,
            tolerance_basis=f"half a unit in the last printed digit of "
                            f"{np.format_float_positional(seed_row.seed_hz, trim='-')} Hz"))
    result.notes += _notes(loo, ci, directions, table, config, at_bound, log_b, star)
    return result


def _notes(loo, ci, directions, table, config, at_bound, log_b, star) -> list[str]:
    notes = []
    refit = loo[loo.loo_refit.notna()]
    if len(refit):
        notes.append("Refitted without themselves: " + "; ".join(
            f"{r.target} predicted {math.exp(r.loo_refit) - 1:+.1%} (fitted "
            f"{math.exp(r.fitted_residual) - 1:+.1%}, {r.refit_nfev} evaluations)"
            for r in refit.itertuples()) + ".")
        for r in refit[refit.leverage > 0.5].itertuples():
            bound = [k for k in FREE if min(abs(math.log(getattr(r, f"refit_{k}") / b))
                                             for b in BOUNDS_HZ[k]) < 1e-3]
            notes.append(f"{r.target} has leverage {r.leverage:.2f}: the linearised "
                         f"prediction {r.loo_linearised:+.3g} (log) extrapolates along a "
                         f"direction the other rows leave free, while the refit "
                         f"({r.loo_refit:+.3g}) stops at the bounds of "
                         f"{', '.join(bound) or 'no constant'}; the refit is the prediction.")
    rigid = loo[loo.target.isin(RESIDUALS) & loo.target.isin(list(TARGET))]
    predicted = ", ".join(f"{r.target} {math.exp(r.loo_linearised) - 1:+.0%}"
                          for r in rigid.itertuples())
    notes.append(f"Rigid targets: leverage at most {rigid.leverage.max():.2g}, so each is "
                 f"predicted as badly as it is fitted (linearised leave-one-out {predicted})"
                 "; only the Table 4-1 rows inform the constants. Refitted only: "
                 f"{', '.join(config.refit_targets) or 'none'} (max {config.max_evaluations} "
                 "evaluations each).")
    notes.append(f"H1 with B from the other rigid targets: B = {math.exp(log_b):.4g} N "
                 f"against {star.crew_amplitude_n:.4g} N from H1, H1 predicted "
                 f"{math.exp(loo[loo.target == 'H1'].loo_linearised.iloc[0]) - 1:+.1%}.")
    for scale, group in ci.groupby("scale", sort=False):
        unbounded = group[~group.within_fit_bounds].constant.tolist()
        best = directions[directions.scale == scale].iloc[0]
        combo = " + ".join(f"{best[f'log_{k}']:.2f} log {k}" for k in FREE)
        notes.append(f"{scale}: s = {group.s_log.iloc[0]:.3g}; 95 % intervals of "
                     f"{', '.join(unbounded) or 'no constant'} leave the fit bounds; the "
                     f"best-determined combination {combo} has sd {best.sd_log:.3g} "
                     f"(x{math.exp(best.sd_log):.3g} at 1 sigma).")
    if any(at_bound):
        notes.append("At a fit bound (interval one-sided, set by the bound; left out of the "
                     "leverages): " + ", ".join(k for k, b in zip(FREE, at_bound, strict=True)
                                                 if b) + ".")
    for n in TABLE_4_1_FITTED:
        notes.append(f"{n}: most sensitive to {table.loc[n, 'most_sensitive']} "
                     f"({table.loc[n, table.loc[n, 'most_sensitive']]:+.2f}), then "
                     f"{table.loc[n, 'second']} ({table.loc[n, table.loc[n, 'second']]:+.2f}).")
    return notes
