"""Study: IOG slewing on the nonlinear three-body model (seed 000 Section 5, H15, H16).

Two NASA slew profiles (eqs 1-4, ``theta = 1.136 tanh((t_c - t)/tau)``: profile 1,
Earth tracking, t_c = 372 s, tau = 65 s; profile 2, 50 % higher rates, t_c = 246
s, tau = 43 s), two telescopes (baseline, Table 2-5; slewing telescope, Table 5-1)
with their Table 2-5 gains (2 Hz), the calibrated gyro and torquer, the suspension
at 1/20 of nominal stiffness. Slew axes: -y, the unit axis at 45 deg to -x and
-y, and "45deg-per-axis": the profile applied about both -x and -y (the unit
45 deg axis with sqrt(2) times the angle), the reading of the seed's 45 deg runs
that its H16 numbers support.

Each case runs twice: +-50 s about the peak-rate instant from the proper
initialisation of :mod:`studies.slewing_sim` (the seed's method), and the whole
profile from rest at t = 0 (affordable here: under a second per run). Table 5-2
quantities come from both; the seed comparisons use the full profiles. The
payload sweep moves body 3 along the line from the slewing telescope (fraction 0)
to the baseline telescope (fraction 1) and beyond, in mass, inertia and hinge
offset, with Table 2-4 gains on the body-3 inertia, and finds the largest inertia
that keeps the pedestal within the small-angle limit and the isolators within
the elongation limit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from arcsec.design.gains import PIDGains
from arcsec.design.loops import Gyro, Torquer
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.ips.loops import SensorActuator, calibrated
from arcsec.plants.ips.slew_control import EigenaxisSlew, SlewController, TanhProfile
from arcsec.plants.ips.slewing_linear import TELESCOPES
from arcsec.plants.ips.slewing_nonlinear import SlewingBodies, SlewingModel
from arcsec.plants.ips.slewing_sim import simulate, slew_metrics, slew_series, small_angle_limit_rad
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import (
    DEVIATES,
    REPRODUCED,
    SeedComparison,
    StudyResult,
    config_dict,
)
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress

NAME = "iog-slewing"
TITLE = "IOG slewing, nonlinear three-body model (Section 5, Table 5-2)"
REPRODUCES = ("seed000:H15", "seed000:H16", "seed000:Table 5-2")

PROFILES = {1: TanhProfile(1.136, 372.0, 65.0), 2: TanhProfile(1.136, 246.0, 43.0)}
_D = 2**-0.5
#: name -> (unit axis in pedestal/reference axes, factor on the profile angle)
AXES = {"-y": ((0.0, -1.0, 0.0), 1.0), "45deg": ((-_D, -_D, 0.0), 1.0),
        "45deg-per-axis": ((-_D, -_D, 0.0), 2**0.5)}
GAIN_SECTION = {"baseline": "control", "slewing": "slewing_control"}
#: Our reading of the seed's 45 deg run (profile 1, L3633-3637); its other runs are -y.
SEED_AXIS_45 = "45deg-per-axis"


@dataclass(frozen=True)
class Config:
    """Cases (telescopes, profiles 1/2, axis names of :data:`AXES`); the half window
    (s) and the output steps (s) of window and whole-profile runs; CVODES tolerances
    and step cap (s); the elongation limit (m); the payload sweep (fractions along
    slewing -> baseline telescope, axis, loop bandwidth in Hz for Table 2-4 gains)."""

    telescopes: tuple[str, ...] = field(default=("slewing", "baseline"),
                                        metadata={"choices": TELESCOPES})
    profiles: tuple[int, ...] = field(default=(1, 2), metadata={"choices": tuple(PROFILES)})
    axes: tuple[str, ...] = field(default=("-y", "45deg", "45deg-per-axis"),
                                  metadata={"choices": tuple(AXES)})
    window_s: float = 50.0
    window_dt_s: float = 0.25
    full_dt_s: float = 0.5
    rtol: float = 1e-8
    atol: float = 1e-10
    max_step_s: float = 0.05
    elongation_limit_m: float = 0.1016
    sweep_fractions: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5)
    sweep_axis: str = field(default="45deg", metadata={"choices": tuple(AXES)})
    sweep_bandwidth_hz: float = 2.0


def slew_law(gains, sa: SensorActuator) -> SlewController:
    """The slew law with per-axis gains and the calibrated gyro and torquer."""
    return SlewController(tuple(gains), Gyro(sa.gyro_hz, sa.gyro_damping), Torquer(sa.torquer_hz))


def table_controller(telescope: str, sa: SensorActuator) -> SlewController:
    """The Table 2-5 gains of a telescope (2 Hz)."""
    p = plant_params("iog-slewing")
    sec = GAIN_SECTION[telescope]
    return slew_law((PIDGains(*(p[f"{sec}.{k}"][i] for k in ("K_R", "K_P", "K_I")))
                     for i in range(3)), sa)


def slew_for(profile: int, axis: str) -> EigenaxisSlew:
    """Profile 1 or 2 about a named axis (:data:`AXES`)."""
    n, factor = AXES[axis]
    pr = PROFILES[profile]
    return EigenaxisSlew(TanhProfile(factor * pr.amplitude_rad, pr.center_s, pr.tau_s), n)


def run_case(model: SlewingModel, ctl: SlewController, slew: EigenaxisSlew, config: Config,
             window: bool) -> dict[str, np.ndarray]:
    """Series of one run: the +-window about the peak rate, or the whole profile."""
    pr = slew.profile
    t0, t1 = ((pr.center_s - config.window_s, pr.center_s + config.window_s) if window
              else (0.0, pr.duration_s))
    dt = config.window_dt_s if window else config.full_dt_s
    traj = simulate(model, ctl, slew, t0, t1, dt, config.rtol, config.atol,
                    config.max_step_s)
    return {"t": traj.t - pr.center_s, **slew_series(model, slew, traj)}


def family_body3(p, fraction: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Body 3 at ``fraction`` along slewing (0) -> baseline (1) telescope: (kg, kg*m^2, m)."""
    ends = [(p[f"{pre}.m3"], p[f"{j}.J3"], p[f"{r}.r2"]) for pre, j, r in (
        ("slewing_telescope",) * 3, ("mass", "inertia", "geometry"))]
    return tuple((1 - fraction) * a + fraction * b for a, b in zip(*ends, strict=True))


def payload_sweep(config: Config, sa: SensorActuator) -> pd.DataFrame:
    """Full-profile maxima against the body-3 family, both profiles, the sweep axis."""
    p = plant_params("iog-slewing")
    base = SlewingBodies.from_params(p, "slewing")
    rows = []
    for f in progress(config.sweep_fractions, "payload sweep"):
        m3, J3, r2 = family_body3(p, f)
        model = SlewingModel(base.with_body3(m3, J3, r2))
        ctl = slew_law((table_gains(J, config.sweep_bandwidth_hz) for J in J3), sa)
        for prof in config.profiles:
            m = slew_metrics(run_case(model, ctl, slew_for(prof, config.sweep_axis), config,
                                      window=False))
            rows.append({"fraction": f, "m3_kg": m3, "J3y_kgm2": J3[1], "r2_m": r2[2],
                         "profile": prof, **m})
    return pd.DataFrame(rows)


def limit_inertia(sweep: pd.DataFrame, profile: int, metric: str, limit: float) -> float:
    """Largest J3y (kg*m^2) with ``metric <= limit``: first crossing, linear between
    sweep points; NaN when the first point already exceeds it, inf when none does."""
    s = sweep[sweep.profile == profile].sort_values("J3y_kgm2")
    x, y = s.J3y_kgm2.to_numpy(), s[metric].to_numpy()
    over = np.flatnonzero(y > limit)
    if over.size == 0:
        return float("inf")
    i = over[0]
    if i == 0:
        return float("nan")
    return float(x[i - 1] + (limit - y[i - 1]) * (x[i] - x[i - 1]) / (y[i] - y[i - 1]))


def _history_figure(histories: dict[str, dict], angle_limit: float, elong_limit: float):
    """Pedestal rotation, elongation, hinge torque and tracking error against time."""
    fig, axes = plt.subplots(2, 2, figsize=(8.0, 5.6), sharex=True)
    panels = (("pedestal rotation (rad)", lambda s: np.linalg.norm(s["pedestal_rot"], axis=1),
               angle_limit, "small-angle limit"),
              ("largest isolator elongation (m)",
               lambda s: np.linalg.norm(s["elongation"], axis=2).max(axis=1), elong_limit,
               "elongation limit"),
              ("hinge torque (N m)", lambda s: np.linalg.norm(s["torque"], axis=1), None, ""),
              ("tracking error (arcsec)", lambda s: np.linalg.norm(s["tracking"], axis=1),
               None, ""))
    for ax, (label, value, limit, limit_label) in zip(axes.flat, panels, strict=True):
        for case, s in histories.items():
            ax.plot(s["t"], value(s), lw=1, label=case)
        if limit is not None:
            ax.axhline(limit, color="k", ls="--", lw=1, label=limit_label)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time from the peak-rate instant (s)")
    axes[0, 0].legend(fontsize=6)
    axes[0, 1].legend(fontsize=6)
    fig.suptitle("IOG slews, whole profiles (nonlinear three-body model)", fontsize=10)
    fig.tight_layout()
    return fig


#: Full-profile runs drawn in the time-history figure.
HISTORY_CASES = (("slewing", 2, "-y"), ("baseline", 1, SEED_AXIS_45), ("baseline", 2, "-y"))
_TOL = 0.10
_LOST_LAW = "the seed's slew law, initialisation, gyro and torquer are lost (reconstructed here)"


def _case_rows(config: Config, sa: SensorActuator) -> tuple[pd.DataFrame, dict[str, dict]]:
    """Table 5-2 rows (window and full run of every case) and the figure's histories."""
    p = plant_params("iog-slewing")
    models = {tel: SlewingModel(SlewingBodies.from_params(p, tel)) for tel in config.telescopes}
    cases = [(tel, prof, ax) for tel in config.telescopes for prof in config.profiles
             for ax in config.axes]
    rows, histories = [], {}
    for tel, prof, ax in progress(cases, "slew cases"):
        ctl, slew = table_controller(tel, sa), slew_for(prof, ax)
        for window in (True, False):
            series = run_case(models[tel], ctl, slew, config, window)
            rows.append({"telescope": tel, "profile": prof, "axis": ax,
                         "run": "window" if window else "full", **slew_metrics(series)})
            if not window and (tel, prof, ax) in HISTORY_CASES:
                histories[f"{tel}, profile {prof}, {ax}"] = series
    return pd.DataFrame(rows), histories


def _metric(full: pd.DataFrame, telescope: str, cases, metric: str) -> float:
    """Largest ``metric`` over ``(profile, axis)`` cases of a telescope's full runs."""
    sel = [full[(full.telescope == telescope) & (full.profile == prof) & (full.axis == ax)]
           [metric].iloc[0] for prof, ax in cases]
    return float(max(sel))


def _compare(item: str, seed: float, ours: float, unit: str, source: str, why: str,
             context: str = "", tolerance: float = _TOL) -> SeedComparison:
    """A comparison noted with ``why`` when it deviates, with ``context`` when it does not."""
    ok = abs(ours - seed) <= tolerance * abs(seed)
    return SeedComparison(item, seed, ours, unit, tolerance, source, context if ok else why,
                          status=REPRODUCED if ok else DEVIATES)


def _h15(full: pd.DataFrame) -> list[SeedComparison]:
    seed_runs = ((1, "-y"), (2, "-y"), (1, SEED_AXIS_45))
    why = ("ours is lower and the seed's verdict (satisfactory) stands; the slewing "
           "telescope's geometry (Fig 5-1) is lost: m3 = 1225 kg is derived, r2 = 1.039 m "
           f"is Table 2-5's; {_LOST_LAW}")
    return [
        _compare("H15 slewing telescope: max pedestal rotation", 9.12e-2,
                 _metric(full, "slewing", seed_runs, "pedestal_rot_rad"), "rad", "L3638", why),
        _compare("H15 slewing telescope: max isolator elongation", 2.65e-2,
                 _metric(full, "slewing", seed_runs, "elongation_m"), "m", "L3638", why),
        _compare("H15 slewing telescope: max hinge torque, profile 2", 1.69,
                 _metric(full, "slewing", ((2, "-y"),), "torque_Nm"), "N*m", "L3639", why),
        _compare("H15 slewing telescope: max tracking error, profile 2", 1.474,
                 _metric(full, "slewing", ((2, "-y"),), "tracking_arcsec"), "arcsec", "L3640",
                 why),
    ]


def _h16(full: pd.DataFrame) -> list[SeedComparison]:
    per_axis = ("the profile about both -x and -y (the unit 45 deg axis at sqrt(2) times the "
                "angle and rate): the reading of the seed's 45 deg run that these numbers fit")
    readings = ((SEED_AXIS_45, f"the seed linearises the pedestal (L1875); {_LOST_LAW}",
                 per_axis),
                ("45deg", "a unit 45 deg axis slews at the profile's own rate; the seed's "
                 f"numbers fit the profile about both -x and -y ({SEED_AXIS_45})", ""))
    out = []
    for axis, why, context in readings:
        for label, seed, metric, unit in (
                ("pedestal rotation about x", 0.176, "pedestal_rot_x_rad", "rad"),
                ("pedestal rotation about y", 0.179, "pedestal_rot_y_rad", "rad"),
                ("max isolator elongation", 9.161e-2, "elongation_m", "m")):
            out.append(_compare(f"H16 baseline, profile 1, {axis}: {label}", seed,
                                _metric(full, "baseline", ((1, axis),), metric), unit,
                                "L3642-3644", why, context))
    p2 = ((2, "-y"),)
    angle, eps = (_metric(full, "baseline", p2, m) for m in ("pedestal_rot_rad",
                                                             "small_angle_error"))
    out.append(_compare("H16 baseline, profile 2: small-angle pedestal broken (1 = yes)", 1.0,
                        1.0 - _metric(full, "baseline", p2, "small_angle_valid"), "-",
                        "L3645-3646", "the pedestal stays within the small-angle limit",
                        f"pedestal rotation {angle:.3f} rad about -y, small-angle error "
                        f"{eps:.0%}", tolerance=0.0))
    return out


def _payload(config: Config, sweep: pd.DataFrame, angle_limit: float) -> pd.DataFrame:
    """Largest body-3 inertia J3y (kg*m^2) per profile and limit; "stated limits" is the
    small-angle pedestal together with the configured elongation limit."""
    criteria = [("small-angle pedestal", "pedestal_rot_rad", angle_limit)]
    criteria += [(f"elongation {lim * 100:.2f} cm", "elongation_m", lim)
                 for lim in sorted({0.0265, 0.0508, config.elongation_limit_m})]
    rows = []
    for prof in config.profiles:
        found = {label: limit_inertia(sweep, prof, metric, limit)
                 for label, metric, limit in criteria}
        stated = (found["small-angle pedestal"],
                  found[f"elongation {config.elongation_limit_m * 100:.2f} cm"])
        rows += [{"profile": prof, "criterion": label, "limit": limit, "max_J3y_kgm2": found[label]}
                 for label, _, limit in criteria]
        rows.append({"profile": prof, "criterion": "stated limits", "limit": np.nan,
                     "max_J3y_kgm2": float(np.fmin(*stated))})
    return pd.DataFrame(rows)


def _notes(table: pd.DataFrame, config: Config, angle_limit: float) -> list[str]:
    """Window against whole-profile runs, and the cases that leave the model's domain."""
    full = table[table.run == "full"].reset_index(drop=True)
    window = table[table.run == "window"].reset_index(drop=True)
    valid = (full.small_angle_valid & window.small_angle_valid).to_numpy()
    cols = ["pedestal_rot_rad", "elongation_m", "torque_Nm"]
    gap = (window[cols] / full[cols] - 1).abs().to_numpy()[valid].max()
    late = full[~full.small_angle_valid & (full.tracking_arcsec > 1.5 * window.tracking_arcsec)]
    tumbled = full[full.pedestal_rot_rad > np.pi / 2]
    name = lambda r: f"{r.telescope} profile {r.profile} {r.axis}"  # noqa: E731
    notes = [f"The +-{config.window_s:g} s windows (the seed's runs, properly initialised) "
             f"differ from the whole-profile runs by at most {gap:.1%} in pedestal rotation, "
             "elongation and torque where the pedestal stays within the small-angle limit; "
             "the comparisons use the whole profiles.",
             f"Small-angle limit: the first-order attitude matrix I + theta~ in error by "
             f"{0.1:.0%}, i.e. {angle_limit:.4f} rad of pedestal rotation."]
    if len(late):
        notes.append("Beyond the small-angle limit the window misses the worst of the slew: "
                     "the pedestal keeps swinging on its suspension after the rate peak and "
                     "the tracking error grows late in the profile (" +
                     "; ".join(name(r) for r in late.itertuples()) + ").")
    if len(tumbled):
        notes.append("The pedestal tumbles (rotation beyond 90 deg, isolators stretched far "
                     "past any physical travel) in " + "; ".join(
                         name(r) for r in tumbled.itertuples()) + ": the IOG cannot make "
                     "that slew; the numbers of those rows only mark the failure.")
    return notes


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    angle_limit = small_angle_limit_rad()
    table, histories = _case_rows(config, sa)
    result.add_table("table_5_2", "Table 5-2: maxima per case; pedestal rotation relative to "
                     "the orbiter (rad, orbiter axes and angle), pedestal translation (m), "
                     "isolator elongation (m), hinge torque (N m), tracking error (arcsec), "
                     "small-angle error of the pedestal rotation (-); runs: +-50 s window "
                     "about the peak rate, or the whole profile", table)
    full = table[table.run == "full"]
    needed = {(t, pr, a) for t in ("slewing", "baseline") for pr in (1, 2)
              for a in ("-y", "45deg", SEED_AXIS_45)}
    if needed <= set(zip(full.telescope, full.profile, full.axis, strict=True)):
        result.comparisons += _h15(full) + _h16(full)
    result.notes += _notes(table, config, angle_limit)

    sweep = payload_sweep(config, sa)
    result.add_table("payload_sweep", f"Whole-profile maxima about the {config.sweep_axis} "
                     "axis along the body-3 family (fraction 0 = slewing, 1 = baseline "
                     "telescope; m3 kg, J3y kg m^2, r2 m; metrics as Table 5-2)", sweep)
    limits = _payload(config, sweep, angle_limit)
    result.add_table("payload_limit", "Largest body-3 inertia J3y (kg m^2) within each limit "
                     "(rad or m), per profile (inf: never exceeded in the sweep, NaN: "
                     "exceeded at its first point)", limits)
    if 1 in config.profiles:
        result.comparisons.append(_payload_comparison(config, limits, angle_limit))
    result.figures["time_histories"] = _history_figure(histories, angle_limit,
                                                       config.elongation_limit_m)
    for metric, label, limit in (("pedestal_rot_rad", "peak pedestal rotation (rad)",
                                  angle_limit),
                                 ("elongation_m", "peak isolator elongation (m)",
                                  config.elongation_limit_m)):
        curves = {f"profile {pr}": list(sweep[sweep.profile == pr].sort_values("J3y_kgm2")
                                        [metric]) for pr in config.profiles}
        result.figures[f"payload_{metric.split('_')[0]}"] = sweep_figure(
            sorted(set(sweep.J3y_kgm2)), curves, "body-3 inertia J3y (kg m^2)", label,
            f"IOG {label.split(' (')[0]} against payload inertia", requirement=limit,
            seed_points=[(1.0e3, limit, "seed: doubtful above ~1e3 kg m^2")])
    return result


def _payload_comparison(config: Config, limits: pd.DataFrame,
                        angle_limit: float) -> SeedComparison:
    ours = float(limits[(limits.profile == 1) & (limits.criterion == "stated limits")]
                 .max_J3y_kgm2.iloc[0])
    finite = limits.max_J3y_kgm2[np.isfinite(limits.max_J3y_kgm2)]
    return _compare(
        "Payload limit, profile 1: largest J3y within the stated limits", 1.0e3, ours,
        "kg*m^2", "L3647", "the seed does not state its limits; ours are the small-angle "
        f"pedestal ({angle_limit:.3f} rad) and {config.elongation_limit_m * 100:.2f} cm "
        f"elongation about the {config.sweep_axis} axis; over the limits of the payload "
        f"table and both profiles ours spans {finite.min():.0f}-{finite.max():.0f} kg m^2",
        tolerance=0.5)
