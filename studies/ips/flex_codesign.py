"""Study: least interface stiffness by three methods, bending filters and a robust requirement.

Goes beyond seed 000 section 4 on the problems of Table 4-1 (``flex-table-4-1``):

1. **Sweep and bisection** (:func:`design.stiffness.sweep_and_bisect`) of the
   spectral abscissa or of the simulated peak error, beside the parameter-locus
   crossing (:func:`design.stiffness.neutral_stiffness`).
2. **Co-design with CasADi/IPOPT** (:mod:`design.codesign`): minimise the log
   stiffness factor subject to a Lyapunov stability certificate with decay rate
   ``decay_per_s`` and, for the +-1 arcsec rows, the simulated peak error.
   A joint problem on the IOG (telescope gyros) also frees the loop bandwidth
   and adds a gridded disk-margin floor and the 1 arcsec requirement.
3. **Certificates** (:mod:`design.certificates`) of every co-design optimum: a
   Lyapunov certificate of the full flexible closed loop just above the optimum
   (and its failure just below), an LMI decay-rate certificate (cvxpy +
   Clarabel) and H-infinity and energy-to-peak bounds of the crew-force to
   pointing-error channel on its balanced truncation.

Every optimum is re-verified by the closed-loop eigenvalues and by
:func:`design.margins.loop_margins` on the governing axis. The default rows are
the neutral-stability ones and FP case 1 (+-1 arcsec); the SEPB and FP case 3
+-1 arcsec rows (``rows`` setting) cost about 25 s and 20 s more. The single-axis
two-inertia loop of ``flex-single-axis``, where the Routh-Hurwitz answer is
exact, checks that the methods agree.

Beyond the seed: a notch, a phase lead or a roll-off (lag) filter at the
interface mode, retuned to the mode at every stiffness and mistuned by up to
+-30 %, and the
neutral stiffness over a model set (interface damping ratio 0.005-0.05,
telescope inertia +-50 %, the controller designed for the nominal telescope)
with a +-30 % interface-frequency allowance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd
import scipy.linalg

from arcsec.design.certificates import (
    balanced_truncation,
    energy_to_peak_bound,
    flexible_certificate,
    hinf_bound,
    lmi_decay_certificate,
    modal_form,
    split_free,
)
from arcsec.design.codesign import (
    CodesignProblem,
    Constraint,
    certificate_constraint,
    gridded_disk_margin,
    solve_codesign,
)
from arcsec.design.constants import ARCSEC_PER_RAD
from arcsec.design.loops import PointingLoop, closed_loop_matrices, lead_lag, loop_transfer, notch
from arcsec.design.margins import loop_margins
from arcsec.design.stiffness import CallableFamily, neutral_stiffness, sweep_and_bisect
from arcsec.design.timeresponse import simulate_profile
from arcsec.plants.ips import two_inertia_loop as single
from arcsec.plants.ips.loops import CREW_INPUTS, calibrated, gimbal_loop
from arcsec.plants.ips.two_inertia_loop import routh_neutral_factor
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import StudyResult, config_dict
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress
from arcsec.studies.ips import interface_rows as t41

NAME = "flex-codesign"
TITLE = "Least interface stiffness: bisection, CasADi co-design and LMI certificates; " \
        "bending filters; robust requirement"
REPRODUCES = ("seed000:Table 4-1",)
BRACKET = 1e-3  # relative step either side of an optimum for the certificate bracket


@dataclass(frozen=True)
class Config:
    decay_per_s: float = 1e-4
    bisection_rtol: float = 1e-5
    rows: tuple[str, ...] = field(
        default=tuple(r.key for r in t41.ROWS if r.requirement == "neutral") + (
            "fp-case1-1arcsec",), metadata={"choices": tuple(t41.ROW)})
    joint_codesign: bool = True
    disk_margin_min: float = 0.5
    joint_bandwidth_hz: tuple[float, float] = (1.0, 4.0)
    filter_mistuning: tuple[float, ...] = (0.7, 1.0, 1.3)
    robust_damping_ratios: tuple[float, ...] = (0.005, 0.01, 0.05)
    robust_inertia_factors: tuple[float, ...] = (0.5, 1.0, 1.5)
    robust_frequency_error: float = 0.3


def _log_problem(p0: float, lo: float, hi: float, constraints) -> CodesignProblem:
    return CodesignProblem(("log_p",), (math.log(p0),), (math.log(lo),), (math.log(hi),), (1.0,),
                           tuple(constraints))


def _lmi_threshold(matrix_at, lo: float, hi: float, decay: float, rtol: float):
    """Bisection on LMI feasibility (decay-rate certificate of the modal realisation)."""
    def infeasible(p):
        return 0.0 if lmi_decay_certificate(modal_form(matrix_at(p))[0].A, decay).certified \
            else 1.0
    return sweep_and_bisect(infeasible, 0.5, lo, hi, n_grid=6, rtol=rtol)


def _single_axis_methods(loop, lo: float, hi: float, decay: float, rtol: float) -> list:
    """(method, factor, effort) of every method on one two-inertia loop."""
    family = loop.family()
    flexible = family.deflated()
    exact = routh_neutral_factor(loop, lo, hi, decay=decay)
    locus = neutral_stiffness(family, lo, hi, decay=decay, n_grid=100)
    bis = sweep_and_bisect(family.abscissa, -decay, lo, hi, rtol=rtol)
    cd = solve_codesign(_log_problem(hi, lo, hi, [certificate_constraint(
        lambda x: flexible.matrix(math.exp(x[0])), 0, decay)]))
    lmi = _lmi_threshold(flexible.matrix, lo, hi, decay, rtol)
    return [("Routh-Hurwitz (exact)", exact.factor, "-"),
            ("parameter locus", locus.factor, f"{locus.evaluations} eig"),
            ("sweep + bisection", bis.value, f"{bis.evaluations} eig"),
            ("CasADi/IPOPT + Lyapunov", math.exp(cd.x[0]),
             f"{cd.iterations} it / {cd.evaluations} ev"),
            ("LMI bisection (Clarabel)", lmi.value, f"{lmi.evaluations} LMI")]


def _single_axis(config: Config) -> pd.DataFrame:
    """All methods on the single-axis loops, where the Routh-Hurwitz answer is exact."""
    sa_config = single.SingleAxisCase()
    lo = (sa_config.f_lo_hz / sa_config.reference_hz) ** 2
    hi = (sa_config.f_hi_hz / sa_config.reference_hz) ** 2
    rows = []
    for body in (1, 2):
        loop = single.make_loop(sa_config, body)
        methods = _single_axis_methods(loop, lo, hi, config.decay_per_s, config.bisection_rtol)
        exact = methods[0][1]
        rows += [{"loop": f"gyro on body {body}", "method": method,
                  "K_Nm_per_rad": p * loop.K_ref, "cantilever_hz": single.cantilever_hz(loop, p),
                  "rel_diff_to_exact": p / exact - 1, "effort": effort}
                 for method, p, effort in methods]
    return pd.DataFrame(rows)


def _pointing_constraint(s, sa) -> Constraint:
    return Constraint("peak_error", lambda x: -math.log(s.peak_arcsec(math.exp(x[0]), sa)),
                      "-log(peak crew-motion error / 1 arcsec) (-)")


def _certify(s, p: float, decay: float, pointing: bool, sa) -> dict:
    """Method 3 and the re-verification at the optimum p (see module docstring)."""
    above = flexible_certificate(s.family.matrix(p * (1 + BRACKET)), s.n_free, decay,
                                 modal=False)
    below = flexible_certificate(s.family.matrix(p * (1 - BRACKET)), s.n_free, decay,
                                 modal=False)
    closed = s.closed(p * (1 + BRACKET))
    inputs, outputs = list(closed.input_labels), list(closed.output_labels)
    b = closed.B[:, [inputs.index(c) for c in CREW_INPUTS]] @ np.asarray(t41.CREW_DIRECTION)
    c = closed.C[[outputs.index(o) for pair in s.row.outputs for o in pair]]
    flexible, _ = split_free(closed.A, b[:, None], c, s.n_free)
    reduced = balanced_truncation(flexible.A, flexible.B, flexible.C, rtol=1e-4, max_order=24)
    lmi = lmi_decay_certificate(reduced.parts.A, decay)
    out = {"lyapunov_above": above.certified, "lyapunov_below": below.certified,
           "lyapunov_residual": above.residual, "reduced_order": reduced.parts.A.shape[0],
           "reduction_hinf_error_bound": reduced.error_bound, "lmi_decay": lmi.certified}
    if pointing:
        hinf, e2p = hinf_bound(reduced.parts), energy_to_peak_bound(reduced.parts)
        profile = sa.profile(t41.CREW_DIRECTION)
        energy = math.sqrt(2 * profile.amplitude_n**2 * profile.pulse_interval_s / 3)
        out |= {"hinf_rad_per_N": hinf.value, "hinf_certified": hinf.certified,
                "energy_to_peak_rad_per_Ns05": e2p.value,
                "peak_bound_arcsec": e2p.value * energy * ARCSEC_PER_RAD,
                "e2p_certified": e2p.certified}
    plant = s.model.scaled(s.row.term, p).to_statespace()
    axis = 1 if s.row.plant == "fp" else t41.governing_axis(s, p, _crossing_hz(s, p))
    m = loop_margins(loop_transfer(plant, s.loop, "actuator", axis), n_rigid=s.n_free,
                     allow_unstable=True, n_grid=300)
    return out | {"abscissa_per_s": s.family.abscissa(p), "margins_axis": t41.AXES[axis],
                  "margins_stable": m.stable, "disk_alpha": m.disk.alpha,
                  "gain_margin_db": m.gain_margin_db}


def _crossing_hz(s, p: float) -> float:
    """Frequency (Hz) of the least-damped flexible eigenvalue at p."""
    lam = np.linalg.eigvals(s.family.matrix(p))
    lam = lam[np.abs(lam) > 1e-6]
    return abs(lam[np.argmax(lam.real)].imag) / (2 * math.pi)


def _row(row, config: Config, sa, offset_cm: float) -> dict:
    if row.key == "sepb-gimbal-1arcsec":
        row = replace(row, overrides=(("geometry.r4", f"[0, 0, {offset_cm}] cm"),))
    s = t41.setup(row, sa)
    pointing = row.requirement == "pointing"
    lo, hi = ((t41.pointing_segment(s, sa, t41.POINTING_HI_HZ)[:2]) if pointing
              else (s.factor(row.bandwidth_hz / 20), s.factor(t41.F_HI_HZ)))
    a = config.decay_per_s
    if pointing:
        bis = t41.pointing_answer(s, sa, t41.POINTING_HI_HZ)[1]
        locus_p = math.nan
    else:
        bis = sweep_and_bisect(s.family.abscissa, -a, lo, hi, rtol=config.bisection_rtol)
        locus_p = neutral_stiffness(s.family, lo, hi, decay=a).factor
    constraints = [certificate_constraint(lambda x: s.family.matrix(math.exp(x[0])), s.n_free,
                                          a)]
    if pointing:
        constraints.append(_pointing_constraint(s, sa))
    cd = solve_codesign(_log_problem(hi, lo, hi, constraints), fd_method="forward")
    p_cd = math.exp(cd.x[0])
    out = {"row": row.key, "requirement": row.requirement,
           "bisection_hz": s.frequency(bis.value), "bisection_evaluations": bis.evaluations,
           "locus_hz": s.frequency(locus_p) if math.isfinite(locus_p) else math.nan,
           "codesign_hz": s.frequency(p_cd), "codesign_status": cd.status,
           "codesign_iterations": cd.iterations, "codesign_evaluations": cd.evaluations,
           "codesign_vs_bisection": p_cd / bis.value - 1,
           "k_codesign_Nm_per_rad": s.stiffness(p_cd, 1)}
    return out | _certify(s, p_cd, a, pointing, sa)


def _joint(config: Config, sa) -> dict:
    """IOG, telescope gyros: least stiffness over (stiffness, bandwidth) with margins and 1 arcsec.

    Constraints: the Lyapunov certificate, the gridded disk margin of the
    governing (y) axis (grid clustered at the lightly damped closed-loop poles)
    above ``disk_margin_min`` and the peak crew-motion error (0 deg look angle,
    first 15 s sampled every 10 ms) at most 1 arcsec. IPOPT starts from the
    reference interface (p = 1) at 2.2 Hz. The answer is re-verified on all
    three axes with :func:`design.margins.loop_margins` and over 30 s at 5 ms.
    """
    from arcsec.design.freqresp import frequency_grid
    from arcsec.design.loops import close_loop

    row = t41.ROW["iog-telescope"]
    params = plant_params(row.plant)
    s = t41.setup(row, sa)
    profile = sa.profile(t41.CREW_DIRECTION)

    def pieces(x):
        loop = gimbal_loop(params, math.exp(x[1]), sa, sensor_body="telescope")
        return s.model.scaled(row.term, math.exp(x[0])).to_statespace(), loop

    def disk(x):
        plant, loop = pieces(x)
        omega = frequency_grid(np.linalg.eigvals(closed_loop_matrices(plant, loop)[0]),
                               n_log=100, origin_tol=1e-6)
        return gridded_disk_margin([loop_transfer(plant, loop, "actuator", 1)],
                                   omega) - config.disk_margin_min

    def peak(x):
        closed = close_loop(*pieces(x))
        r = simulate_profile(closed, profile, 15.0, 0.01, CREW_INPUTS, outputs=t41.LOS[0])
        e = np.linalg.norm(r.y, axis=1)
        return -math.log(float(e.max()) * ARCSEC_PER_RAD)

    cert = certificate_constraint(lambda x: closed_loop_matrices(*pieces(x))[0], s.n_free,
                                  config.decay_per_s)
    lo_bw, hi_bw = config.joint_bandwidth_hz
    p_top = s.factor(t41.F_HI_HZ)
    problem = CodesignProblem(("log_p", "log_bandwidth_hz"), (0.0, math.log(2.2)),
                              (math.log(s.factor(1.0)), math.log(lo_bw)),
                              (math.log(p_top), math.log(hi_bw)), (1.0, 0.0),
                              (cert, Constraint("disk_margin", disk, "alpha - alpha_min (-)"),
                               Constraint("peak_error", peak, "-log(peak / 1 arcsec) (-)")))
    cd = solve_codesign(problem, fd_method="forward")
    p, bw = math.exp(cd.x[0]), math.exp(cd.x[1])
    plant, loop = pieces(cd.x)
    margins = [loop_margins(loop_transfer(plant, loop, "actuator", i), n_rigid=s.n_free,
                            allow_unstable=True) for i in range(3)]
    closed = close_loop(plant, loop)
    r = simulate_profile(closed, profile, 30.0, 0.005, CREW_INPUTS, outputs=t41.LOS[0])
    verified_peak = float(np.linalg.norm(r.y, axis=1).max()) * ARCSEC_PER_RAD
    return {"interface_param_hz": s.frequency(p), "k_y_Nm_per_rad": s.stiffness(p, 1),
            "f_eq11_hz": math.sqrt(s.stiffness(p, 1) / row.j_eff) / (2 * math.pi),
            "bandwidth_hz": bw, "status": cd.status, "iterations": cd.iterations,
            "evaluations": cd.evaluations,
            "grid_disk_margin": cd.constraints["disk_margin"] + config.disk_margin_min,
            "peak_arcsec": math.exp(-cd.constraints["peak_error"]),
            "certificate_margin": cd.constraints["lyapunov_certificate"],
            "verified_stable": all(m.stable for m in margins),
            "verified_disk_alpha_min": min(m.disk.alpha for m in margins),
            "verified_gain_margin_db_min": min(m.gain_margin_db for m in margins),
            "verified_peak_arcsec_5ms": verified_peak,
            "neutral_hz_at_2hz": s.frequency(t41.neutral_answer(s).factor)}


def _mode_frequencies(s, axis_terms, p: float) -> list[float]:
    """Per axis, the plant mode (Hz) with the largest strain-energy share in that axis's spring."""
    K = s.model.K + (p - 1.0) * s.model.K_terms[s.row.term]
    w2, phi = scipy.linalg.eigh(K, s.model.M)
    flexible = w2 > 1e-6 * w2.max()
    out = []
    for Ki in axis_terms:
        share = np.where(flexible, np.einsum("ij,ik,kj->j", phi, Ki, phi) /
                         np.where(flexible, w2, 1.0), 0.0)
        out.append(math.sqrt(w2[int(np.argmax(share))]) / (2 * math.pi))
    return out


FILTERS = {
    "notch (zeta 0.05/0.5)": lambda f: (notch(f, 0.05, 0.5),),
    "phase lead (f/2 -> 2f)": lambda f: (lead_lag(f / 2, 2 * f),),
    "roll-off lag (2f -> f/2)": lambda f: (lead_lag(2 * f, f / 2),),
}


def _retuned(s, terms, make, mistuning: float) -> CallableFamily:
    """Closed loop with ``make(f)`` filters at ``mistuning`` times each axis's interface mode."""
    def matrix(p):
        modes = _mode_frequencies(s, terms, p)
        loop = PointingLoop(tuple(replace(c, filters=make(mistuning * modes[i]))
                                  for i, c in enumerate(s.loop.channels)))
        return closed_loop_matrices(s.model.scaled(s.row.term, p).to_statespace(), loop)[0]
    return CallableFamily(matrix, s.n_free)


def _intervals(s, unstable) -> str:
    return "; ".join(f"{s.frequency(a):.3g}-{s.frequency(b):.3g}" for a, b in unstable)


def _filters(config: Config, sa) -> pd.DataFrame:
    rows = []
    for key in ("iog-telescope", "iog-gimbal"):
        s = t41.setup(t41.ROW[key], sa)
        terms = t41.axis_terms(s)
        lo, hi = s.factor(s.row.bandwidth_hz / 20), s.factor(t41.F_HI_HZ)
        base = neutral_stiffness(s.family, lo, hi)
        rows.append({"row": key, "filter": "none", "mistuning": 1.0,
                     "neutral_interface_hz": s.frequency(base.factor), "stiffness_ratio": 1.0,
                     "unstable_intervals_hz": _intervals(s, base.unstable)})
        for name, make in FILTERS.items():
            for mis in progress(config.filter_mistuning, f"{key} {name}"):
                ns = neutral_stiffness(_retuned(s, terms, make, mis), lo, hi, n_grid=50)
                rows.append({"row": key, "filter": name, "mistuning": mis,
                             "neutral_interface_hz": s.frequency(ns.factor),
                             "stiffness_ratio": ns.factor / base.factor,
                             "unstable_intervals_hz": _intervals(s, ns.unstable)})
    return pd.DataFrame(rows)


def _robust(config: Config, sa) -> pd.DataFrame:
    rows = []
    for key in ("iog-telescope", "iog-gimbal"):
        row = t41.ROW[key]
        params = plant_params(row.plant)
        for zeta in config.robust_damping_ratios:
            d = params["interface_56.d_per_hz"] * zeta / 0.01
            for fac in config.robust_inertia_factors:
                J = params["inertia.J6"] * fac
                ov = {"interface_56.d_per_hz": f"[{d[0]}, {d[1]}, {d[2]}] N*m*s/rad/Hz",
                      "inertia.J6": f"[{J[0]}, {J[1]}, {J[2]}] kg*m^2"}
                s = t41.setup(row, sa, plant_overrides=ov)
                a = t41.neutral_answer(s)
                rows.append({"row": key, "damping_ratio": zeta, "inertia_factor": fac,
                             "neutral_interface_hz": s.frequency(a.factor),
                             "k_y_Nm_per_rad": s.stiffness(a.factor, 1)})
    return pd.DataFrame(rows)


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    single_axis = _single_axis(config)
    result.add_table("single_axis", "Single-axis loops: neutral stiffness with decay rate "
                     f"{config.decay_per_s:g} 1/s (N*m/rad, cantilever Hz) by every method, "
                     "relative difference to the exact Routh-Hurwitz answer, effort and time "
                     "(s)", single_axis)
    worst = single_axis.groupby("method").rel_diff_to_exact.apply(lambda v: v.abs().max())
    result.notes.append("Single axis, largest relative difference to the exact Routh-Hurwitz "
                        "stiffness: " + ", ".join(f"{m} {v:.1e}" for m, v in worst.items()
                                                  if v > 0) + ".")
    offset_cm = t41.sepb_offset_for(t41.SEPB_OFFSET_FRACTION, sa)
    rows = [_row(t41.ROW[k], config, sa, offset_cm) for k in progress(config.rows, "rows")]
    neutral = [r for r in rows if r["requirement"] == "neutral"]
    result.notes.append(
        "Table 4-1 rows: co-design and bisection agree to "
        f"{max(abs(r['codesign_vs_bisection']) for r in rows):.1e} relative; at every "
        "neutral-stability optimum the Lyapunov certificate holds 0.1 % stiffer and fails 0.1 % "
        "softer: " + str(all(r["lyapunov_above"] and not r["lyapunov_below"] for r in neutral))
        + ".")
    result.add_table("rows", "Table 4-1 rows: our interface frequency (Hz) by sweep + "
                     "bisection, parameter locus and CasADi co-design (decay "
                     f"{config.decay_per_s:g} 1/s), effort, time (s); certificates of the "
                     "co-design optimum (Lyapunov just above / below, LMI decay and H-infinity "
                     "/ energy-to-peak bounds on the balanced truncation) and its "
                     "re-verification (eigenvalues, loop margins)", pd.DataFrame(rows))
    if config.joint_codesign:
        joint = _joint(config, sa)
        result.add_table("joint", "IOG, telescope gyros: least stiffness over (stiffness, "
                         f"bandwidth) with disk margin >= {config.disk_margin_min:g}, "
                         "+-1 arcsec and a Lyapunov certificate; IPOPT's answer and its "
                         "re-verification", pd.DataFrame([joint]))
        ratio = joint["interface_param_hz"] / joint["neutral_hz_at_2hz"]
        result.notes.append(
            f"Joint co-design: bandwidth {joint['bandwidth_hz']:.3f} Hz and interface "
            f"{joint['interface_param_hz']:.3g} Hz, {ratio:.2f} times the neutral frequency "
            f"(eq 11: {joint['f_eq11_hz']:.3g} Hz); the seed asks for 1.5-2 times (5.692 Hz) "
            "without stating a margin, so the closeness to our number depends on the "
            "disk-margin floor chosen here. The disk-margin constraint is evaluated on a "
            f"grid: the refined recheck over all axes gives {joint['verified_disk_alpha_min']:.4f} "
            f"against the gridded {joint['grid_disk_margin']:.4f}.")
    filters = _filters(config, sa)
    result.add_table("filters", "Bending filter at the interface mode, retuned at every "
                     "stiffness and mistuned by a factor: neutral interface frequency (Hz) "
                     "and stiffness ratio to no filter", filters)
    filtered = filters[filters["filter"] != "none"]
    mistuning = sorted(filtered.mistuning.unique())
    result.figures["filters"] = sweep_figure(
        mistuning, {"no filter": [1.0] * len(mistuning)}
        | {f"{row}, {name}": list(g.sort_values("mistuning").stiffness_ratio)
           for (row, name), g in filtered.groupby(["row", "filter"])},
        "filter frequency / interface mode frequency", "neutral stiffness / no filter",
        "Bending filters: neutral stiffness against filter mistuning", requirement=None)
    for key, group in filtered.groupby(["row", "filter"]):
        result.notes.append(f"{key[0]}, {key[1]}: stiffness ratio to no filter "
                            + ", ".join(f"{r.stiffness_ratio:.3g} at x{r.mistuning:g}"
                                        for r in group.itertuples()) + ".")
    robust = _robust(config, sa)
    result.add_table("robust_models", "Neutral interface frequency (Hz) and k_y (N*m/rad) over "
                     "the model set (interface damping ratio, telescope inertia factor); "
                     "gains for the nominal telescope", robust)
    err = config.robust_frequency_error
    nominal = robust[(robust.damping_ratio == 0.01) & (robust.inertia_factor == 1.0)]
    summary = robust.groupby("row").neutral_interface_hz.max().rename("worst_hz").reset_index()
    summary["nominal_hz"] = summary.row.map(dict(zip(nominal.row, nominal.neutral_interface_hz,
                                                      strict=True)))
    summary["robust_hz"] = summary.worst_hz / (1 - err)
    summary["robust_stiffness_ratio"] = (summary.robust_hz / summary.nominal_hz) ** 2
    result.add_table("robust", f"Robust requirement: worst model, then +{err:.0%} interface "
                     "frequency allowance (Hz; stiffness ratio to nominal)", summary)
    return result
