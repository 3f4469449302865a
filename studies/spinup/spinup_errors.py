"""Study: errors of spinning up and thrusting symmetric rigid bodies (seed 002, JPL TR 32-644).

Reproduces the Ranger spin-up example (section III-J), the Table 1 thrust cases
(Apollo-shaped capsule at s0 = 1, 2, 5, 10 rad/s and Ranger at 30 rad/s), the
Appendix B variable-mass Ranger burn by numerical integration, the Table B-1 mass
budget and the Table C-1 Scout misalignment statistics; checks every closed form used
against the nonlinear rigid-body reference; lays out the chronological error plan of
section VI; and carries the spin-up wobble into the balloon-drop capsule's attitude
budget at the start of measurement.

Where the OCR lost a value (the Table 1 ``K``, the Fig. B-2 geometry) the study takes a
named input: the Apollo cross acceleration ``N`` is fitted to the Appendix B plot
extents (a calibration shown beside Fig. 19's reading), and the Ranger geometry is a
stated assumption.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.optimize
from matplotlib.figure import Figure

from arcsec.plants.spinning.body import (
    BurningMotorBody,
    SpinUpTorque,
    SymmetricBody,
    ThrustLoad,
    simulate,
    wobbling_start,
)
from arcsec.plants.spinning.spinup import (
    DampedElement,
    ThrustPhase,
    YoYo,
    combine_errors,
    energy_ratio,
    fresnel_e,
    fresnel_peak,
    instantaneous_spinup_error,
    spinup_coefficients,
    spinup_errors,
    tumble_rate_radps,
    zero_spin_burn,
)
from arcsec.plants.units import to_si
from arcsec.studies.framework.base import DEVIATES, SeedComparison, StudyResult, config_dict
from arcsec.studies.framework.deps import dependency

NAME = "spinup-errors"
DEPENDS = ("leveling-mechanism",)
TITLE = "Spin-up wobble, thrust-misalignment velocity dispersion and the error plan (seed 002)"
REPRODUCES = ("seed002:H3", "seed002:H4", "seed002:H5", "seed002:H6", "seed002:H7",
              "seed002:H8", "seed002:H9", "seed002:H11", "seed002:H12", "seed002:H13",
              "seed002:H15", "seed002:H17", "seed002:H18", "seed002:H19", "seed002:H21",
              "seed002:H22", "seed002:Table 1", "seed002:Table B-1", "seed002:Table C-1")

G0_MPS2 = 9.80665

# Table 1 (L1289-1307): shape, burn time, (s0 rad/s, theta0 rad) pairs.
APOLLO_LAM, APOLLO_BURN_S = 1 / 3, 5.0
APOLLO_CASES = ((1.0, 0.025), (2.0, 0.013), (5.0, 0.005), (10.0, 0.003))
RANGER_LAM, RANGER_SPIN, RANGER_THETA0, RANGER_BURN_S = -0.75, 30.0, 0.001, 9.6
RANGER_K_READINGS = (-5000.0, -10000.0, -20000.0)
TABLE1_EPS = 0.004  # thrust misalignment, rad (Table 1, Appendix C)
# Table B-1 (L1961-1977) and the Introduction (L257-277).
RANGER_THRUST_LBF, RANGER_PAYLOAD_LB, RANGER_FLOW_LB_S = 5500.0, 96.0, 20.0
RANGER_STATED_DV_FT_S = 8800.0
TABLE1_K_APOLLO = 216.4
FIG19_K_APOLLO = 0.159

# Section III-J (L847-893): the example's inputs, its K's read off Figs 13-14, its results.
SEED_GAMMA, SEED_TIPOFF, SEED_T1 = 0.006, 0.005, 1.0
SEED_RANGER_K = {"K1": -0.208 + 0.094j, "K2": 0.034 + 0.129j, "K3": -0.238 + 0.671j,
                 "K4": 0.263 + 0.438j}
SEED_RANGER_ERRORS = {"beta": -0.0011 + 0.0012j, "alpha_I": -0.0001 + 0.0062j,
                      "E": 0.005 + 0.001j}
SEED_RANGER_E_ABS = 0.005

# Appendix B, Figs B-12...B-15: lowest and highest axis ticks of the Re/Im alpha_I plots.
APPENDIX_B_TICKS = {1.0: (-0.22123, 0.12773), 2.0: (-0.07507, 0.06267),
                    5.0: (-0.00903, 0.00727), 10.0: (-0.00361, 0.00343)}

# Table C-1 (L2191-2209), maximum effective misalignment, deg; NaN where illegible,
# obscured (dagger) or not flown.
SCOUT_TABLE_C1 = pd.DataFrame(
    [("ST-6", 0.100, 0.074, 0.026, 0.011), ("ST-9", 0.228, 0.048, np.nan, np.nan),
     ("S-113", 0.079, 0.033, np.nan, np.nan), ("S-114", 0.096, 0.064, np.nan, np.nan),
     ("S-115", np.nan, 0.136, 0.048, 0.077), ("S-116", 0.090, 0.012, np.nan, 0.020),
     ("S-118", 0.127, 0.027, 0.071, 0.182), ("S-119", 0.215, 0.103, 0.065, 0.034),
     ("S-120", 0.134, 0.015, 0.109, 0.455), ("S-122", 0.159, 0.029, 0.069, 0.092),
     ("S-127", 0.130, 0.014, 0.062, 0.077), ("S-132", 0.177, 0.077, 0.110, 0.016)],
    columns=["vehicle", "stage2_pitch_deg", "stage2_yaw_deg", "stage3_pitch_deg",
             "stage3_yaw_deg"])


@dataclass(frozen=True)
class Config:
    """Study inputs. Seed values unless marked as an assumption.

    Spin-up: jet misalignment, tip-off rate and spin-up time for the Table 1 bodies and the
    error plan; the defaults are the Ranger example's (section III-J), applied to Apollo
    as an assumption (same spin system). The seed comparisons of the example always use
    the example's own inputs. Thrust: the Ranger cross accelerations are the Table 1
    ``K`` values read as ``N = |K| eps/20.4`` (the reference's fit to the Fig. 25-27
    ticks; the K definition is lost).
    Appendix B Ranger (Table B-1 masses and thrust; Fig. B-2 being lost, the geometry is
    assumed): payload pitch inertia, roll inertia, motor and nozzle offsets chosen so that
    ``lam`` runs from -0.69 to -0.65 (the Fig. B-2 fragments) and ``N`` starts near the
    K = -10,000 reading. Yo-yo: assumed weights and radius. Capsule budget (seed 001): package
    inertias and spin (Fig. 12 case), tip-off at release, the leveling residual at
    release (read from the ``leveling-mechanism`` study: the peak capsule tilt its
    design of ``leveling_option`` holds in the ``leveling_case`` simulation, actuator
    limits enforced), assumed spin-up time and jet misalignment, and the 0.1 deg
    release tolerance.
    """

    spinup_jet_misalignment_rad: float = 0.006
    spinup_tipoff_radps: float = 0.005
    spinup_time_s: float = 1.0
    ranger_cross_accel_radps2: tuple[float, ...] = (0.98, 1.96, 3.92)
    ranger_payload_pitch_inertia_lb_in2: float = 40000.0
    ranger_roll_inertia_lb_in2: float = 14000.0
    ranger_motor_offset_in: float = 9.0
    ranger_nozzle_offset_in: float = 7.0
    yoyo_weight_lb: float = 1.0
    yoyo_radius_in: float = 15.0
    capsule_transverse_inertia_kgm2: float = 0.3
    capsule_spin_inertia_kgm2: float = 0.18
    capsule_spin_hz: float = 0.5
    capsule_tipoff_deg_s: float = 0.1
    capsule_spinup_time_s: float = 5.0
    capsule_jet_misalignment_rad: float = 0.006
    leveling_option: str = "option 2 clamped"
    leveling_case: str = "60 arcmin swing"
    release_tolerance_deg: float = 0.1


def _last_digit_tolerance(seed: float, decimals: int, units: float) -> float:
    """Relative tolerance of ``units`` units in the last of ``decimals`` printed decimals."""
    return units * 10.0**-decimals / abs(seed)


def _spinup_run(body: SymmetricBody, spin_radps: float, spinup_time_s: float,
                misalignment_rad: float, tipoff_radps: float, t_eval):
    """Nonlinear constant-torque spin-up from rest with tip-off along the body x-axis."""
    load = SpinUpTorque.for_final_spin(body, spin_radps, spinup_time_s, misalignment_rad)
    return simulate(body, load, [tipoff_radps, 0.0, 0.0], t_eval)


# ----------------------------------------------------------------------------------------
# Section III: spin-up


def _ranger_spinup(result: StudyResult) -> None:
    """Section III-J example: K's, errors, seed comparisons and the nonlinear check."""
    gamma, w0, t1 = SEED_GAMMA, SEED_TIPOFF, SEED_T1
    k = spinup_coefficients(RANGER_LAM, RANGER_SPIN, t1)
    err = spinup_errors(k, gamma, w0)
    seed_beta = gamma * SEED_RANGER_K["K1"] + w0 * SEED_RANGER_K["K2"]
    seed_alpha = gamma * SEED_RANGER_K["K3"] + w0 * SEED_RANGER_K["K4"]
    seed_e = seed_beta - 1j * seed_alpha
    body = SymmetricBody.from_shape(RANGER_LAM)
    sim = _spinup_run(body, RANGER_SPIN, t1, gamma, w0, [0.0, t1])
    sim_wobble, sim_axis = float(sim.wobble_rad()[-1]), float(abs(sim.alpha_I()[-1]))
    sim_momentum = float(abs(sim.momentum_direction()[-1]))
    slip = (-math.sqrt(math.pi / (abs(RANGER_LAM) * RANGER_SPIN * t1))
            * np.exp(-0.5j * RANGER_LAM * RANGER_SPIN * t1)
            * fresnel_e(math.sqrt(abs(RANGER_LAM) * RANGER_SPIN * t1 / math.pi)))
    k1_note = (f"|K1| agrees ({abs(SEED_RANGER_K['K1']):.4f} seed, {abs(k.k1):.4f} ours) and "
               "K2-K4 agree to the printed digit, so lam, s0 and t1 are right; the seed's value "
               f"equals -(pi/(|lam| s0 t1))^1/2 exp(-i lam s0 t1/2) E(u1) = "
               f"{slip.real:+.4f}{slip.imag:+.4f}i, a sign slip for lam < 0. The nonlinear "
               f"run's wobble {sim_wobble:.6f} rad matches |beta| from our K1 "
               f"({abs(err.beta):.6f}); the seed's K1 gives {abs(seed_beta):.6f}.")
    source = "section III-J, L887-893 (K's read off Figs 13-14)"
    ours_k = {"K1": k.k1, "K2": k.k2_s, "K3": k.k3, "K4": k.k4_s}
    for name, seed in SEED_RANGER_K.items():
        for part, s, o in (("Re", seed.real, ours_k[name].real),
                           ("Im", seed.imag, ours_k[name].imag)):
            deviates = name == "K1"
            result.comparisons.append(SeedComparison(
                f"Ranger {name} {part} (lam = -3/4, s0 = 30 rad/s, t1 = {t1:g} s)", s, o,
                "s" if name in ("K2", "K4") else "-", _last_digit_tolerance(s, 3, 1.0), source,
                k1_note if deviates else "", DEVIATES if deviates else None))
    result.comparisons.append(SeedComparison(
        "Ranger |K1| from the printed parts", abs(SEED_RANGER_K["K1"]), abs(k.k1), "-",
        _last_digit_tolerance(abs(SEED_RANGER_K["K1"]), 3, 1.0), source))
    ours_err = {"beta": err.beta, "alpha_I": err.alpha_I, "E": err.seed_error}
    seeds_k_err = {"beta": seed_beta, "alpha_I": seed_alpha, "E": seed_e}
    follow = ("follows from the K1 slip: the seed's own K's give {v} (row 'from the seed's "
              "K's'); the nonlinear run confirms ours")
    for name, seed in SEED_RANGER_ERRORS.items():
        for part, pick in (("Re", np.real), ("Im", np.imag)):
            s = float(pick(seed))
            tol = _last_digit_tolerance(s, 4 if name != "E" else 3, 0.5)
            c_ours = float(pick(ours_err[name]))
            within = abs(c_ours - s) <= tol * abs(s)
            result.comparisons.append(SeedComparison(
                f"Ranger {name} {part} (gamma = {gamma:g} rad, omega0 = {w0:g} rad/s)", s,
                c_ours, "rad", tol, "section III-J, L887-893",
                "" if within else follow.format(v=f"{float(pick(seeds_k_err[name])):.5f}"),
                None if within else DEVIATES))
            result.comparisons.append(SeedComparison(
                f"Ranger {name} {part} from the seed's K's", s, float(pick(seeds_k_err[name])),
                "rad", tol, "section III-J, L887-893 (arithmetic of eqs 21, 26, 28)"))
    e_tol = _last_digit_tolerance(SEED_RANGER_E_ABS, 3, 0.5)
    result.comparisons.append(SeedComparison(
        "Ranger |E|", SEED_RANGER_E_ABS, abs(err.seed_error), "rad", e_tol,
        "section III-J, L893", follow.format(v=f"|E| = {abs(seed_e):.4f}") + "; the exact "
        f"momentum tilt is {abs(err.momentum_direction):.5f} rad", DEVIATES))
    result.comparisons.append(SeedComparison(
        "Ranger |E| from the seed's K's", SEED_RANGER_E_ABS, abs(seed_e), "rad", e_tol,
        "section III-J, L893"))
    result.comparisons.append(SeedComparison(
        "Table 1 Ranger theta0 'based on output of Section III'", RANGER_THETA0, abs(err.beta),
        "rad", 0.1, "Table 1 footnote, L1299-1307",
        f"the section III example gives |beta| = {abs(err.beta):.5f} rad (the seed's own K's: "
        f"{abs(seed_beta):.5f}); 0.001 is an order-of-magnitude pick", DEVIATES))
    peak = fresnel_peak()
    result.comparisons.append(SeedComparison(
        "Fresnel bound constant max|C + iS|", 0.95, peak.modulus, "-",
        _last_digit_tolerance(0.95, 2, 0.5), "eqs (33), (36), L719-731",
        f"peak at v = {peak.argument:.4f}"))

    rows = [{"quantity": q, "closed_form_rad": cf, "nonlinear_rad": nl, "seed_rad": sd}
            for q, cf, nl, sd in (
                ("|beta| (z-axis to momentum)", abs(err.beta), sim_wobble, abs(seed_beta)),
                ("|alpha_I| (z-axis from Z0)", abs(err.alpha_I), sim_axis, abs(seed_alpha)),
                ("momentum tilt |-i alpha_I + beta exp(i s0 t1/2)|",
                 abs(err.momentum_direction), sim_momentum, np.nan),
                ("|E| = |beta - i alpha_I| (eq 28 as printed)", abs(err.seed_error), np.nan,
                 SEED_RANGER_E_ABS),
                ("RSS (eq 27, after a coast)", err.rss, np.nan, np.nan),
                ("t1 -> 0 estimate (eq 37)", instantaneous_spinup_error(
                    RANGER_LAM, RANGER_SPIN, gamma, w0), np.nan, np.nan))]
    result.add_table("ranger_spinup", f"Ranger spin-up errors (rad) for gamma = {gamma:g} rad, "
                     f"omega0 = {w0:g} rad/s, t1 = {t1:g} s: closed forms, nonlinear rigid-body "
                     "run, and the seed's K's (seed_rad)", pd.DataFrame(rows))
    instant = instantaneous_spinup_error(RANGER_LAM, RANGER_SPIN, gamma, w0)
    tilt = abs(err.momentum_direction)
    result.notes.append(
        "Eq (37)'s t1 -> 0 estimate is called 'usually the lowest value' (L741-747); for "
        f"Ranger it gives {instant:.5f} rad, "
        + ("above" if instant > tilt else "at or below")
        + f" the t1 = {t1:g} s momentum tilt {tilt:.5f} rad"
        + (", so it is not the lowest there." if instant > tilt else "."))


def _spinup_cases(config: Config, result: StudyResult) -> None:
    """Spin-up errors for every Table 1 shape and spin, against Table 1's theta0."""
    gamma, w0, t1 = (config.spinup_jet_misalignment_rad, config.spinup_tipoff_radps,
                     config.spinup_time_s)
    rows = []
    for lam, s0, th0 in [(APOLLO_LAM, s, th) for s, th in APOLLO_CASES] + [
            (RANGER_LAM, RANGER_SPIN, RANGER_THETA0)]:
        k = spinup_coefficients(lam, s0, t1)
        err = spinup_errors(k, gamma, w0)
        rows.append({"lam": lam, "s0_radps": s0, "abs_K1": abs(k.k1), "abs_K2_s": abs(k.k2_s),
                     "abs_K3": abs(k.k3), "abs_K4_s": abs(k.k4_s), "abs_beta_rad": abs(err.beta),
                     "abs_alpha_I_rad": abs(err.alpha_I),
                     "momentum_tilt_rad": abs(err.momentum_direction), "rss_rad": err.rss,
                     "t1_zero_estimate_rad": instantaneous_spinup_error(lam, s0, gamma, w0),
                     "table1_theta0_rad": th0,
                     "tipoff_for_theta0_radps": th0 * (1 + lam) * s0})
    result.add_table("spinup_cases", f"Spin-up errors of the Table 1 bodies (gamma = {gamma:g} "
                     f"rad, omega0 = {w0:g} rad/s, t1 = {t1:g} s); angles rad, K2 and K4 in s. "
                     "tipoff_for_theta0 is the tip-off rate (rad/s) whose wobble "
                     "omega0/((1+lam) s0) equals Table 1's theta0", pd.DataFrame(rows))


def _spinup_limits(config: Config, result: StudyResult) -> None:
    """Shape sweep at the Ranger spin and spin-up time (section III-I limits)."""
    gamma, w0, t1 = (config.spinup_jet_misalignment_rad, config.spinup_tipoff_radps,
                     config.spinup_time_s)
    rows = []
    for lam in (-0.99, -0.9, -0.75, -0.5, 0.0, 1 / 3, 1.0):
        k = spinup_coefficients(lam, RANGER_SPIN, t1)
        err = spinup_errors(k, gamma, w0)
        rows.append({"lam": lam, "abs_K1": abs(k.k1), "abs_K2_s": abs(k.k2_s),
                     "abs_K3": abs(k.k3), "abs_K4_s": abs(k.k4_s),
                     "momentum_tilt_rad": abs(err.momentum_direction),
                     "max_axis_excursion_rad": err.max_axis_excursion})
    result.add_table("spinup_limits", f"Shape limits at s0 = {RANGER_SPIN:g} rad/s, t1 = {t1:g} s"
                     f" (gamma = {gamma:g} rad, omega0 = {w0:g} rad/s): K2 = 1/((1+lam) s0) grows "
                     "without bound as lam -> -1 (thin rod); lam = 0 is the sphere, lam = 1 the "
                     "flat disc (angles rad, K2 and K4 in s)", pd.DataFrame(rows))


def _spinup_profiles(config: Config, result: StudyResult) -> None:
    """Constant torque against a cold-gas blow-down with the same final spin (nonlinear)."""
    gamma, w0, t1 = (config.spinup_jet_misalignment_rad, config.spinup_tipoff_radps,
                     config.spinup_time_s)
    rows = []
    for label, lam, s0 in (("Ranger", RANGER_LAM, RANGER_SPIN), ("Apollo", APOLLO_LAM, 5.0)):
        body = SymmetricBody.from_shape(lam)
        for decay in (math.inf, t1, t1 / 2, t1 / 4):
            load = SpinUpTorque.for_final_spin(body, s0, t1, gamma, decay)
            run = simulate(body, load, [w0, 0.0, 0.0], [0.0, t1])
            rows.append({"body": label, "s0_radps": s0, "decay_time_s": decay,
                         "wobble_rad": float(run.wobble_rad()[-1]),
                         "abs_alpha_I_rad": float(abs(run.alpha_I()[-1])),
                         "momentum_tilt_rad": float(abs(run.momentum_direction()[-1]))})
    frame = pd.DataFrame(rows)
    result.add_table("spinup_profiles", "Spin-up torque profile, nonlinear runs: constant torque "
                     "(decay time inf, the closed forms) against Lz ~ exp(-t/decay) reaching the "
                     f"same spin in t1 = {t1:g} s (gamma = {gamma:g} rad, omega0 = {w0:g} rad/s); "
                     "angles rad, times s", frame)
    ranger = frame[frame["body"] == "Ranger"].iloc[[0, -1]]
    verdict = {q: "conservative" if ranger[c].iloc[1] <= ranger[c].iloc[0] else "not conservative"
               for q, c in (("tilt", "momentum_tilt_rad"), ("wobble", "wobble_rad"))}
    result.notes.append(
        "Section III-C calls the constant-torque closed forms conservative against an early-"
        "peaking (cold-gas) torque. For Ranger a blow-down time of t1/4 moves the momentum "
        f"tilt from {ranger['momentum_tilt_rad'].iloc[0]:.5f} to "
        f"{ranger['momentum_tilt_rad'].iloc[1]:.5f} rad and the wobble from "
        f"{ranger['wobble_rad'].iloc[0]:.5f} to {ranger['wobble_rad'].iloc[1]:.5f} rad: "
        f"{verdict['tilt']} for the tilt, {verdict['wobble']} for the wobble.")


# ----------------------------------------------------------------------------------------
# Section IV: thrusting


def _min_re_alpha(phase: ThrustPhase, t: np.ndarray) -> float:
    return float(phase.attitude(t).real.min())


def _calibrate_apollo(result: StudyResult) -> float:
    """Fit the Apollo ``N`` to the lowest tick of Figs B-12...B-14; return the mean."""
    t = np.linspace(0.0, APOLLO_BURN_S, 20001)
    fits = {}
    for s0, th0 in APOLLO_CASES[:3]:
        low = APPENDIX_B_TICKS[s0][0]
        fits[s0] = scipy.optimize.brentq(
            lambda n, s0=s0, th0=th0, low=low:
            _min_re_alpha(ThrustPhase(APOLLO_LAM, s0, n, TABLE1_EPS, th0), t) - low, 1e-3, 0.5,
            xtol=1e-12)
    n_fit = float(np.mean(list(fits.values())))
    rows = []
    for (s0, th0), fig in zip(APOLLO_CASES, ("B-12", "B-13", "B-14", "B-15"), strict=True):
        a = ThrustPhase(APOLLO_LAM, s0, n_fit, TABLE1_EPS, th0).attitude(t)
        low, high = APPENDIX_B_TICKS[s0]
        ours_low, ours_high = float(min(a.real.min(), a.imag.min())), float(
            max(a.real.max(), a.imag.max()))
        rows.append({"figure": fig, "s0_radps": s0, "theta0_rad": th0,
                     "fitted_N_radps2": fits.get(s0, np.nan), "lowest_tick_rad": low,
                     "lowest_ours_rad": ours_low, "highest_tick_rad": high,
                     "highest_ours_rad": ours_high})
        for label, s, o in (("lowest", low, ours_low), ("highest", high, ours_high)):
            role = "fitted" if label == "lowest" and s0 in fits else "predicted"
            result.comparisons.append(SeedComparison(
                f"Fig. {fig} {label} axis tick of alpha_I (s0 = {s0:g} rad/s, {role})", s, o,
                "rad", 0.03, "Appendix B, Figs B-12...B-15",
                "ticks span the Re/Im alpha_I trace of the exact program; ours from eq (54) with "
                f"the mean fitted N = {n_fit:.5f} rad/s^2"))
    result.add_table("appendix_b_calibration", "Calibration of the Apollo cross acceleration N "
                     "(rad/s^2): eq (54) fitted to the lowest tick of Figs B-12...B-14 (axis "
                     f"extents of the Re/Im alpha_I traces, rad, tb = {APOLLO_BURN_S:g} s); the "
                     f"mean N = {n_fit:.5f} predicts the other extents", pd.DataFrame(rows))
    return n_fit


def _thrust_run(phase: ThrustPhase, burn_time_s: float, samples: int):
    """Nonlinear constant-mass burn with the phase's ``N`` (unit Ix, thrust 1 N, mass 1 kg)."""
    body = SymmetricBody.from_shape(phase.lam)
    load = ThrustLoad(1.0, phase.misalignment_rad,
                      phase.cross_accel_radps2 / phase.misalignment_rad, burn_time_s)
    omega0, q0 = wobbling_start(body, phase.spin_rate_radps, phase.initial_wobble_rad)
    return simulate(body, load, omega0, np.linspace(0.0, burn_time_s, samples), q0)


def _thrust_cases(config: Config, result: StudyResult, n_fit: float) -> dict:
    """Table 1 thrust cases with eq (67) and the nonlinear reference; returns the runs."""
    n_fig19 = FIG19_K_APOLLO * (1 + APOLLO_LAM) / APOLLO_BURN_S
    cases = [(f"Apollo s0={s0:g}, N {src}", APOLLO_LAM, s0, n, th0, APOLLO_BURN_S, 2001)
             for src, n in (("fitted", n_fit), ("Fig. 19", n_fig19)) for s0, th0 in APOLLO_CASES]
    cases += [(f"Ranger K={kk:g}", RANGER_LAM, RANGER_SPIN, n, RANGER_THETA0, RANGER_BURN_S, 4001)
              for kk, n in zip(RANGER_K_READINGS, config.ranger_cross_accel_radps2, strict=True)]
    rows, runs = [], {}
    for label, lam, s0, n, th0, tb, samples in cases:
        phase = ThrustPhase(lam, s0, n, TABLE1_EPS, th0)
        run = _thrust_run(phase, tb, samples)
        t = run.t_s[1:]
        alpha = phase.dispersion(t)
        runs[label] = (phase, run)
        rows.append({"case": label, "lam": lam, "s0_radps": s0, "theta0_rad": th0,
                     "N_radps2": n, "tb_s": tb, "revolutions": phase.revolutions(tb),
                     "alpha0_rad": phase.initial_dispersion,
                     "alpha_inf_rad": phase.asymptotic_dispersion,
                     "max_abs_alpha_rad": float(np.abs(alpha).max()),
                     "abs_alpha_tb_rad": float(abs(alpha[-1])),
                     "envelope_tb_rad": float(phase.envelope(tb)),
                     "final_wobble_max_rad": phase.final_wobble_max,
                     "nulling_N_radps2": phase.nulling_cross_accel_radps2,
                     "max_dev_vs_nonlinear_rad": float(np.abs(run.dispersion()[1:] - alpha).max())})
    result.add_table("table1_thrust", f"Table 1 thrust cases (eps = {TABLE1_EPS:g} rad, "
                     "constant mass): velocity dispersion of eq (67) (angles rad, N rad/s^2, "
                     "tb s); Apollo with N fitted to Appendix B and with Fig. 19's K = 0.159; "
                     "Ranger with the K readings of the config; last column: largest "
                     "|alpha_67 - alpha_nonlinear| over the burn (rad)", pd.DataFrame(rows))
    result.comparisons.append(SeedComparison(
        "Table 1 Apollo K read as l F/Ix = N/eps", TABLE1_K_APOLLO, n_fit / TABLE1_EPS, "1/s^2",
        0.05, "Table 1, L1289-1307 (K definition illegible)",
        f"read as N = K eps, K = 216.4 gives N = {TABLE1_K_APOLLO * TABLE1_EPS:.3f} rad/s^2 and "
        f"alpha_inf = {TABLE1_K_APOLLO * TABLE1_EPS / (1 + APOLLO_LAM):.2f} rad at s0 = 1, "
        f"outside the small-angle theory; the App. B plots fit N = {n_fit:.4f} (table "
        f"appendix_b_calibration), Fig. 19's K gives {n_fig19:.4f}; sqrt(K) eps = "
        f"{math.sqrt(TABLE1_K_APOLLO) * TABLE1_EPS:.4f} matches Apollo but not Ranger", DEVIATES))
    fitted_k19 = ThrustPhase(APOLLO_LAM, 1.0, n_fit, TABLE1_EPS, 0.0).impulse_constant(
        APOLLO_BURN_S)
    result.comparisons.append(SeedComparison(
        "Fig. 19 Apollo K = I_T l eps/Iz", FIG19_K_APOLLO, fitted_k19, "rad/s", 0.05,
        "Fig. 19, L1203-1249",
        f"with the App. B N; Fig. 19's K implies N = {n_fig19:.4f} rad/s^2. The seed's two "
        "Apollo readings differ by this factor; both are run in table1_thrust", DEVIATES))
    return runs


def _ranger_body(config: Config) -> BurningMotorBody:
    """The Appendix B Ranger: Table B-1 masses and flow, the config's geometry (SI)."""
    flow = to_si(RANGER_FLOW_LB_S, "lb", "mass")
    return BurningMotorBody(
        payload_mass_kg=to_si(RANGER_PAYLOAD_LB, "lb", "mass"),
        payload_transverse_inertia_kgm2=to_si(config.ranger_payload_pitch_inertia_lb_in2,
                                              "lb*in^2", "inertia"),
        spin_inertia_kgm2=to_si(config.ranger_roll_inertia_lb_in2, "lb*in^2", "inertia"),
        propellant_mass_kg=flow * RANGER_BURN_S, mass_flow_kgps=flow,
        motor_offset_m=to_si(config.ranger_motor_offset_in, "in", "length"),
        nozzle_offset_m=to_si(config.ranger_nozzle_offset_in, "in", "length"))


def _ranger_variable_mass(config: Config, result: StudyResult) -> None:
    """Appendix B: the Ranger burn with mass, inertia, lever arm and jet damping varying."""
    body = _ranger_body(config)
    thrust = to_si(RANGER_THRUST_LBF, "lbf", "force")
    load = ThrustLoad(thrust, TABLE1_EPS, body.nozzle_arm_m, RANGER_BURN_S, body.mass_flow_kgps)
    omega0, q0 = wobbling_start(body, RANGER_SPIN, RANGER_THETA0)
    t = np.linspace(0.0, RANGER_BURN_S, 4001)
    run = simulate(body, load, omega0, t, q0)
    alpha = run.dispersion()[1:]
    final = float(abs(alpha[-1]))

    def final_gap(n):
        return abs(ThrustPhase(RANGER_LAM, RANGER_SPIN, n, TABLE1_EPS, RANGER_THETA0).dispersion(
            RANGER_BURN_S)) - final

    n_equiv = scipy.optimize.brentq(final_gap, 0.1, 20.0, xtol=1e-10)
    rows = []
    for when, tt in (("ignition", 0.0), ("mid-burn", RANGER_BURN_S / 2),
                     ("burn-out", RANGER_BURN_S * (1 - 1e-9))):
        ix, _ = body.inertia_kgm2(tt)
        rows.append({"time": when, "t_s": tt, "mass_kg": body.mass(tt), "Ix_kgm2": ix,
                     "lam": body.lam(tt), "arm_m": body.nozzle_arm_m(tt),
                     "N_radps2": thrust * TABLE1_EPS * body.nozzle_arm_m(tt) / ix})
    result.add_table("ranger_variable_mass_properties", "Appendix B Ranger body vs time (Table "
                     "B-1 masses, flow and thrust; pitch/roll inertias and offsets assumed, Fig. "
                     "B-2 being lost): mass kg, Ix kg m^2, arm m, N rad/s^2", pd.DataFrame(rows))
    cmp_rows = [{"solution": "exact (variable mass, jet damping)", "N_radps2": np.nan,
                 "max_abs_alpha_rad": float(np.abs(alpha).max()), "abs_alpha_tb_rad": final}]
    for kk, n in zip(RANGER_K_READINGS, config.ranger_cross_accel_radps2, strict=True):
        a = ThrustPhase(RANGER_LAM, RANGER_SPIN, n, TABLE1_EPS, RANGER_THETA0).dispersion(t[1:])
        cmp_rows.append({"solution": f"eq (67), K = {kk:g}", "N_radps2": n,
                         "max_abs_alpha_rad": float(np.abs(a).max()),
                         "abs_alpha_tb_rad": float(abs(a[-1]))})
    n0 = rows[0]["N_radps2"]
    a0 = ThrustPhase(body.lam(0.0), RANGER_SPIN, n0, TABLE1_EPS, RANGER_THETA0).dispersion(t[1:])
    cmp_rows.append({"solution": f"eq (67), ignition lam = {body.lam(0.0):.3f} and N",
                     "N_radps2": n0, "max_abs_alpha_rad": float(np.abs(a0).max()),
                     "abs_alpha_tb_rad": float(abs(a0[-1]))})
    cmp_rows.append({"solution": "eq (67), equivalent constant N", "N_radps2": n_equiv,
                     "max_abs_alpha_rad": np.nan, "abs_alpha_tb_rad": final})
    result.add_table("ranger_variable_mass", "Appendix B Ranger burn by numerical integration "
                     "against the constant-mass eq (67) (lam = -3/4) for the K readings "
                     f"(angles rad, N rad/s^2, eps = {TABLE1_EPS:g} rad, theta0 = "
                     f"{RANGER_THETA0:g} rad)", pd.DataFrame(cmp_rows))
    ignition = float(abs(a0[-1]))
    k10 = next(r["abs_alpha_tb_rad"] for r in cmp_rows if r["solution"] == "eq (67), K = -10000")
    lam_explains = abs(final - ignition) < 0.5 * abs(final - k10)
    result.notes.append(
        "Appendix B says the exact Ranger solution is close to the K = -10,000 approximation "
        "but differs in shape (L1961-1985). With the assumed geometry N rises from "
        f"{n0:.2f} to {rows[-1]['N_radps2']:.2f} rad/s^2; the exact final dispersion "
        f"({final:.4f} rad) equals eq (67) at lam = -3/4 with N = {n_equiv:.2f} rad/s^2, and "
        f"eq (67) with the ignition lam and N gives {ignition:.4f} rad against "
        f"{k10:.4f} rad for K = -10,000"
        + (": the body's own lam (-0.69...-0.65, not -3/4) explains most of the gap to the "
           "K = -10,000 curve." if lam_explains else
           ": the body's own lam does not explain most of the gap to the K = -10,000 curve.")
        + " The comparison depends on the lost Fig. B-2 data.")


def _ranger_mass_budget(result: StudyResult) -> None:
    """Table B-1 and the Introduction: expended fraction, Isp and ideal velocity change."""
    propellant_lb = RANGER_FLOW_LB_S * RANGER_BURN_S
    total_lb = propellant_lb + RANGER_PAYLOAD_LB
    isp_s = RANGER_THRUST_LBF / RANGER_FLOW_LB_S
    ft = to_si(1.0, "ft", "length")
    dv_ft_s = isp_s * G0_MPS2 * math.log(total_lb / RANGER_PAYLOAD_LB) / ft
    ratio = math.exp(RANGER_STATED_DV_FT_S * ft / (isp_s * G0_MPS2))
    result.comparisons.append(SeedComparison(
        "Ranger fraction of mass expended", 2 / 3, propellant_lb / total_lb, "-", 1e-9,
        "Appendix B L1957; Table B-1 (20 lb/s x 9.6 s, 96 lb payload)"))
    result.comparisons.append(SeedComparison(
        "Ranger velocity removed by the retro motor", RANGER_STATED_DV_FT_S,
        dv_ft_s, "ft/s", 0.02, "Introduction L257-277; Table B-1",
        f"ideal rocket equation with Isp = F/mdot = {isp_s:.0f} s and mass ratio "
        f"{total_lb / RANGER_PAYLOAD_LB:.2f}; the stated value implies a ratio of "
        f"{ratio:.2f}, i.e. about {propellant_lb / (ratio - 1) - RANGER_PAYLOAD_LB:.0f} lb "
        "of inert motor mass not listed in Table B-1", DEVIATES))


# ----------------------------------------------------------------------------------------
# Appendices C, D, E and section V


def _scout(result: StudyResult) -> None:
    """Table C-1 statistics against the eps = 0.004 rad design value."""
    eps_deg = math.degrees(TABLE1_EPS)
    result.add_table("table_c1", "Table C-1: Scout maximum effective thrust misalignment (deg); "
                     "blank where illegible, obscured by body oscillations or not flown",
                     SCOUT_TABLE_C1)
    columns = {col.removesuffix("_deg"): SCOUT_TABLE_C1[col]
               for col in SCOUT_TABLE_C1.columns[1:]}
    for stage in ("stage2", "stage3"):
        columns[f"{stage} |(pitch, yaw)| bound"] = np.hypot(
            SCOUT_TABLE_C1[f"{stage}_pitch_deg"], SCOUT_TABLE_C1[f"{stage}_yaw_deg"])
    rows = []
    for name, column in columns.items():
        v = column.dropna()
        rows.append({"component": name, "flights": len(v), "mean_deg": v.mean(),
                     "rms_deg": float(np.sqrt((v**2).mean())), "max_deg": v.max(),
                     "above_0p2_deg": int((v > 0.2).sum()),
                     "above_eps_deg": int((v > eps_deg).sum())})
    result.add_table("scout_statistics", f"Table C-1 statistics (deg) against eps = "
                     f"{TABLE1_EPS:g} rad = {eps_deg:.3f} deg; the "
                     "|(pitch, yaw)| rows are upper bounds (the maxima need not coincide)",
                     pd.DataFrame(rows))
    result.comparisons.append(SeedComparison(
        "design thrust misalignment 0.004 rad in deg", 0.23, eps_deg, "deg",
        _last_digit_tolerance(0.23, 2, 0.5), "Appendix C, L2203-2207"))
    values = SCOUT_TABLE_C1.iloc[:, 1:].to_numpy().ravel()
    values = values[~np.isnan(values)]
    stacked = SCOUT_TABLE_C1.set_index(SCOUT_TABLE_C1.columns[0]).stack()
    flight, component = stacked.idxmax()
    where = component.removesuffix("_deg").replace("_", " ").replace("stage", "stage ")
    stage3 = float(np.nanmean(SCOUT_TABLE_C1[["stage3_pitch_deg", "stage3_yaw_deg"]]))
    result.notes.append(
        f"Table C-1: {int((values > 0.2).sum())} of {values.size} legible maxima exceed 0.2 deg "
        f"('rarely goes above 0.2 deg'); the largest, {stacked.max():.3f} deg ({flight} "
        f"{where}), is the footnoted low-thrust "
        f"case. The stage-3 mean ({stage3:.3f} deg) is "
        + ("below the 0.10 deg peroxide sizing, consistent with 'never exhausted'."
           if stage3 < 0.10 else "at or above the 0.10 deg peroxide sizing."))


def _zero_spin(config: Config, result: StudyResult, n_fit: float) -> None:
    """Appendix D: the same Apollo misalignment torque without spin, by burn time."""
    rows = []
    for tb in (0.25, 0.5, 1.0, 2.0, APOLLO_BURN_S):
        burn = zero_spin_burn(1.0, n_fit, [tb], config.spinup_tipoff_radps)
        rows.append({"tb_s": tb, "turn_angle_rad": config.spinup_tipoff_radps * tb
                     + n_fit * tb**2 / 2,
                     "direction_error_rad": float(burn.direction_error_rad[0]),
                     "magnitude_error": float(burn.magnitude_error[0])})
    result.add_table("zero_spin", f"Appendix D: burn without spin, Apollo N = {n_fit:.4f} rad/s^2"
                     f" and initial rate {config.spinup_tipoff_radps:g} rad/s (angles rad, "
                     "magnitude error = 1 - |V|/(F t/m)); 'unless tb is very small (< 1 s), V_x "
                     "will probably be excessive'", pd.DataFrame(rows))


def _yoyo(config: Config, result: StudyResult) -> None:
    """Appendix E: rigid-cord yo-yo for the Ranger body after burn-out (assumed weights)."""
    yoyo = YoYo(to_si(config.ranger_roll_inertia_lb_in2, "lb*in^2", "inertia"),
                to_si(config.yoyo_weight_lb, "lb", "mass"),
                to_si(config.yoyo_radius_in, "in", "length"))
    inch, lbf = to_si(1.0, "in", "length"), to_si(1.0, "lbf", "force")
    rows = []
    for ratio in (0.0, 0.1):
        cord = yoyo.cord_length_m(ratio)
        for spin in (RANGER_SPIN, 0.9 * RANGER_SPIN):
            rows.append({"design_spin_ratio": ratio, "initial_spin_radps": spin,
                         "cord_in": cord / inch, "final_spin_radps": spin * float(
                             yoyo.spin_ratio(cord)), "despin_time_s": cord / (
                                 yoyo.radius_m * spin),
                         "max_tension_lbf": yoyo.max_tension_N(spin, cord) / lbf})
    result.add_table("yoyo", "Appendix E: rigid-cord yo-yo on the Ranger body after burn-out "
                     f"(Iz = {config.ranger_roll_inertia_lb_in2:g} lb in^2, two "
                     f"{config.yoyo_weight_lb:g} lb weights at {config.yoyo_radius_in:g} in, "
                     "assumed); a cord cut for 30 rad/s removes the same fraction of a 10 % low "
                     "spin (rad/s, in, s, lbf)", pd.DataFrame(rows))


def _nonrigid(result: StudyResult) -> None:
    """Section V: energy ratio (eq 79) and the tumble-rate scaling of the oscillator model."""
    angles = np.radians([0.0, 45.0, 75.0, 90.0])
    rows = [{"lam": lam, **{f"T_ratio_{int(round(math.degrees(a)))}deg": float(
        energy_ratio(lam, a)) for a in angles}, "min_dtheta_dTr_rad": 1 / abs(lam)}
        for lam in (-0.9, -0.75, -0.5, -0.25, -0.1)]
    result.add_table("energy_ratio", "Eq (79): kinetic energy at constant angular momentum, "
                     "T/T0 = 1 + lam sin^2 theta (-), falls to 1 + lam at 90 deg; the wobble moves "
                     "fastest per unit energy at 45 deg, |d theta/dT_r| = 1/|lam| (rad)",
                     pd.DataFrame(rows))
    lam, theta, iz = -0.5, math.radians(30.0), 1.0
    regimes = (("a: stiff, lightly damped (omega_n >> s0, Q >> 1)", 1000.0, 100.0, -4),
               ("b: heavily damped (s0/Q >> omega_n >> s0)", 10.0, 1e-3, -2),
               ("c: soft element (s0 >> omega_n), Explorer I", 0.01, 10.0, 0))
    rows = []
    for label, wn, q, expected in regimes:
        element = DampedElement(0.01, wn, q, 0.5)
        rates = [tumble_rate_radps(lam, iz, s0, theta, element) for s0 in (1.0, 1.05)]
        exponent = math.log(rates[1] / rates[0]) / math.log(1.05)
        rows.append({"case": label, "omega_n_radps": wn, "Q": q, "rate_exponent": exponent,
                     "tumble_time_exponent": -exponent, "reference_time_exponent": expected})
    result.add_table("tumble_scaling", "Section V-E: exponent of s0 in the tumble rate and time "
                     "from the damped-oscillator model (eqs 90-95) at s0 = 1 rad/s, lam = -0.5, "
                     "theta = 30 deg; assumes the forcing varies slowly (theta' << s0) and "
                     "identical bodies; the reference exponents are rebuilt (the OCR drops them)",
                     pd.DataFrame(rows))
    result.notes.append(
        "Explorer I tumbled in 1.5 h and Explorer III (whips removed) took 10 days to wobble "
        "75 deg, a factor 160 (L1373-1401): internal damping is designed in, not out.")


# ----------------------------------------------------------------------------------------
# Section VI error plan and the balloon-drop capsule


def _error_plan(config: Config, result: StudyResult, runs: dict) -> None:
    """Chronological error plan (Fig. 32) for Ranger and Apollo at s0 = 5 rad/s."""
    gamma, w0, t1 = (config.spinup_jet_misalignment_rad, config.spinup_tipoff_radps,
                     config.spinup_time_s)
    columns = {}
    for label, key in (("Ranger (s0 = 30)", f"Ranger K={RANGER_K_READINGS[1]:g}"),
                       ("Apollo (s0 = 5)", "Apollo s0=5, N fitted")):
        phase, run = runs[key]
        spin = spinup_errors(spinup_coefficients(phase.lam, phase.spin_rate_radps, t1), gamma,
                             w0)
        alpha_tb = complex(run.dispersion()[-1])
        full_speed = run.t_s[-1] * math.hypot(1.0, phase.misalignment_rad)  # |F| tb/m
        speed_error = 1 - float(np.linalg.norm(run.velocity_mps[-1])) / full_speed
        columns[label] = [
            w0, 0.0, abs(spin.alpha_I), abs(spin.beta), abs(spin.momentum_direction),
            abs(spin.seed_error), spin.rss, phase.initial_wobble_rad, abs(alpha_tb),
            float(np.abs(run.dispersion()[1:]).max()), speed_error, phase.final_wobble_max,
            combine_errors([spin.momentum_direction, alpha_tb], phases_known=False),
            abs(spin.momentum_direction) + abs(alpha_tb), np.nan]
    steps = (
        ("III-a", "tip-off rate omega0 (rad/s)", "input; its direction defines X0"),
        ("III-a", "displacement theta0 + theta0' dt at spin-up", "input a0, vector-added to "
         "alpha_I; zero here (inertial axes = body axes at spin-up)"),
        ("III-b", "spin-axis displacement |alpha_I|", "eq (26)"),
        ("III-c", "wobble |beta|", "eq (21)"),
        ("III", "momentum tilt, immediate maneuver", "vector sum (phase known): "
         "|-i alpha_I + beta exp(i s0 t1/2)|"),
        ("III", "|E| = |beta - i alpha_I| as printed", "vector sum, eq (28) (spin phase omitted)"),
        ("III", "after a long coast", "RSS (random phase), eq (27)"),
        ("IV", "initial wobble theta0 at ignition (Table 1)", "input from III-c"),
        ("IV-a", "velocity dispersion |alpha(tb)|", "eq (67), nonlinear run"),
        ("IV-a", "largest |alpha| during the burn", "nonlinear run"),
        ("IV-b", "speed error 1 - |v|/(|F| tb/m)", "nonlinear run; neglected by the seed (< 1 %)"),
        ("IV-c", "final wobble max beta_f", "eq (68)"),
        ("VI", "velocity direction error", "RSS of momentum tilt and |alpha(tb)| (the "
         "dispersion direction eta is random relative to the spin-up error)"),
        ("VI", "velocity direction error, worst case", "linear sum (phases aligned)"),
        ("V-a", "non-rigid coast", "not an error: the wobble grows with dissipation for lam < 0 "
         "(Ranger), decays for lam > 0 (Apollo)"))
    frame = pd.DataFrame([{"order": i + 1, "section": sec, "quantity": q, "rule": rule,
                           **{f"{label} rad": v for label, v in zip(columns, values, strict=True)}}
                          for i, ((sec, q, rule), *values) in enumerate(
                              zip(steps, *columns.values(), strict=True))])
    result.add_table("error_plan", "Overall error plan in chronological order (Fig. 32); "
                     f"spin-up with gamma = {gamma:g} rad, omega0 = {w0:g} rad/s, t1 = {t1:g} s, "
                     f"thrust with eps = {TABLE1_EPS:g} rad and Table 1's "
                     "theta0 (values rad unless stated; speed error -)", frame)


def _capsule_errors(config: Config, spinup_time_s: float, misalignment_rad: float,
                    tipoff_deg_s: float):
    lam = config.capsule_spin_inertia_kgm2 / config.capsule_transverse_inertia_kgm2 - 1
    k = spinup_coefficients(lam, 2 * math.pi * config.capsule_spin_hz, spinup_time_s)
    return spinup_errors(k, misalignment_rad, math.radians(tipoff_deg_s))


def _capsule_sweep_row(config: Config, spinup_time_s: float, leveling_deg: float) -> dict:
    """Worst-case capsule error (deg) and the allowance for each source taken alone.

    The axis excursion of one source alone is proportional to it, so the allowance is
    the margin (requirement - leveling residual) over the excursion per unit source.
    """
    margin = config.release_tolerance_deg - leveling_deg
    both = _capsule_errors(config, spinup_time_s, config.capsule_jet_misalignment_rad,
                           config.capsule_tipoff_deg_s)
    per_rad = math.degrees(_capsule_errors(config, spinup_time_s, 1.0, 0.0).max_axis_excursion)
    per_deg_s = math.degrees(_capsule_errors(config, spinup_time_s, 0.0, 1.0).max_axis_excursion)
    return {"spinup_time_s": spinup_time_s,
            "worst_case_deg": leveling_deg
            + math.degrees(both.max_axis_excursion),
            "tipoff_only_deg": config.capsule_tipoff_deg_s * per_deg_s,
            "jet_only_deg": config.capsule_jet_misalignment_rad * per_rad,
            "allowable_jet_misalignment_rad": margin / per_rad,
            "allowable_tipoff_deg_s": margin / per_deg_s}


def _leveling_residual_deg(config: Config) -> float:
    """Capsule tilt at release (deg) the leveling design holds: the leveling study's peak
    tilt after its 30 s capture, for the configured option and swing case."""
    sims = dependency("leveling-mechanism").tables["simulations"][1]
    row = sims[(sims.option == config.leveling_option) & (sims.case == config.leveling_case)]
    if row.empty:
        raise ValueError(f"leveling-mechanism has no simulation '{config.leveling_case}' of "
                         f"'{config.leveling_option}' (have: "
                         f"{sorted(set(zip(sims.option, sims.case, strict=True)))})")
    return float(row.iloc[0].peak_theta_c_deg)


def _capsule_budget(config: Config, result: StudyResult) -> None:
    """Balloon-drop instrument attitude at the start of measurement: leveling + spin-up."""
    t1, gamma = config.capsule_spinup_time_s, config.capsule_jet_misalignment_rad
    err = _capsule_errors(config, t1, gamma, config.capsule_tipoff_deg_s)
    body = SymmetricBody(config.capsule_transverse_inertia_kgm2, config.capsule_spin_inertia_kgm2)
    s0 = 2 * math.pi * config.capsule_spin_hz
    period = 2 * math.pi / ((1 + body.lam) * s0)
    t = np.linspace(0.0, t1 + 1.05 * period, 3001)
    run = _spinup_run(body, s0, t1, gamma, math.radians(config.capsule_tipoff_deg_s), t)
    sim_max = float(np.abs(run.alpha_I()[run.t_s >= t1]).max())
    lev = _leveling_residual_deg(config)
    spin_deg = math.degrees(err.max_axis_excursion)
    rows = [
        ("leveling residual at release", lev, f"leveling-mechanism: peak capsule tilt, "
         f"{config.leveling_option}, {config.leveling_case} (seed 001 claims 0.01 deg)"),
        ("spin-up wobble |beta|", math.degrees(abs(err.beta)), "eq (21)"),
        ("spin-up spin-axis displacement |alpha_I|", math.degrees(abs(err.alpha_I)), "eq (26)"),
        ("momentum tilt", math.degrees(abs(err.momentum_direction)), "vector sum (phase known)"),
        ("spin-up axis excursion: momentum tilt + |beta|", spin_deg, "worst phase of the cone"),
        ("same, nonlinear run", math.degrees(sim_max), "max over one precession period"),
        ("attitude error at start of measurement, worst case", lev + spin_deg, "linear sum"),
        ("attitude error at start of measurement, RSS", combine_errors(
            [lev, spin_deg], phases_known=False), "RSS (leveling and jet directions unrelated)"),
        ("release tolerance", config.release_tolerance_deg, "seed 001 (0.1 deg at release)"),
    ]
    result.add_table("capsule_budget", "Balloon-drop capsule: instrument attitude error at the "
                     "start of measurement (deg) for package Ix = "
                     f"{config.capsule_transverse_inertia_kgm2:g}, Iz = "
                     f"{config.capsule_spin_inertia_kgm2:g} kg m^2, spin {config.capsule_spin_hz:g}"
                     f" Hz, tip-off {config.capsule_tipoff_deg_s:g} deg/s (seed 001), spin-up "
                     f"{t1:g} s (assumed), jet misalignment {gamma:g} rad (assumed)",
                     pd.DataFrame(rows, columns=["term", "value", "rule"]))
    sweep = pd.DataFrame([_capsule_sweep_row(config, tt, lev)
                          for tt in (0.25, 0.5, 1.0, 2.0, 5.0, 10.0)])
    result.add_table("capsule_spinup_time", "Capsule worst-case attitude error at the start of "
                     "measurement vs spin-up time (s): both sources, each alone (deg), and the "
                     "allowance of each source alone (rad, deg/s) within the "
                     f"{config.release_tolerance_deg:g} deg tolerance after the leveling "
                     "residual", sweep)
    at_t1 = _capsule_sweep_row(config, t1, lev)
    result.notes.append(
        f"Capsule: within the {config.release_tolerance_deg:g} deg tolerance, a {t1:g} s spin-up "
        f"allows a jet misalignment of {at_t1['allowable_jet_misalignment_rad']:.5f} rad with no "
        f"tip-off, or a tip-off of {at_t1['allowable_tipoff_deg_s']:.3f} deg/s with no jet "
        f"error; seed 001's {config.capsule_tipoff_deg_s:g} deg/s tip-off alone gives "
        f"{sweep['tipoff_only_deg'].min():.3f}-{sweep['tipoff_only_deg'].max():.3f} deg over "
        "the tabulated spin-up times.")
    result.notes.append(
        f"The capsule package spins about its minor axis (lam = {body.lam:+.2f}): by section V "
        "any internal dissipation makes the wobble grow during the measurement."
        if body.lam < 0 else
        f"The capsule package spins about its major axis (lam = {body.lam:+.2f}): by section V "
        "internal dissipation damps the wobble during the measurement.")


# ----------------------------------------------------------------------------------------
# Figures


def _k_figure() -> Figure:
    """Figs 13-14 recomputed: Re and Im of K1...K4 vs t1 for Ranger."""
    t1 = np.linspace(0.02, 3.0, 150)
    ks = [spinup_coefficients(RANGER_LAM, RANGER_SPIN, t) for t in t1]
    fig = Figure(figsize=(7.0, 5.2))
    axes = fig.subplots(2, 1, sharex=True)
    for name, attr in (("K1", "k1"), ("K2 (s)", "k2_s"), ("K3", "k3"), ("K4 (s)", "k4_s")):
        values = np.array([getattr(k, attr) for k in ks])
        for ax, part in zip(axes, (np.real, np.imag), strict=True):
            ax.plot(t1, part(values), label=name)
    for name, seed in SEED_RANGER_K.items():
        for ax, part in zip(axes, (np.real, np.imag), strict=True):
            ax.plot([SEED_T1], [part(seed)], "k*", ms=8,
                    label="seed (L887-893)" if name == "K1" else None)
    for ax, label in zip(axes, ("Re K", "Im K"), strict=True):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=5, fontsize=7)
    axes[0].set_title("Ranger spin-up coefficients, lam = -3/4, s0 = 30 rad/s (Figs 13-14)",
                      fontsize=10)
    axes[1].set_xlabel("spin-up time t1 (s)")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def _dispersion_figure(runs: dict) -> Figure:
    """Figs 21-24 recomputed: |alpha(t)| for Apollo, eq (67), envelope and nonlinear run."""
    fig = Figure(figsize=(7.0, 5.2))
    axes = fig.subplots(2, 2).ravel()
    for ax, (s0, th0) in zip(axes, APOLLO_CASES, strict=True):
        phase, run = runs[f"Apollo s0={s0:g}, N fitted"]
        t = run.t_s[1:]
        closed = np.abs(phase.dispersion(t))
        ax.plot(t, closed, label="eq (67)")
        ax.plot(t[::100], np.abs(run.dispersion()[1:])[::100], "k.", ms=3, label="nonlinear")
        ax.plot(t, phase.envelope(t), "C1--", lw=1, label="envelope (75)")
        ax.axhline(phase.asymptotic_dispersion, color="C2", ls=":", lw=1, label="alpha_inf")
        ax.set_ylim(0, 1.3 * closed.max())
        ax.set_title(f"s0 = {s0:g} rad/s, theta0 = {th0:g} rad", fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=6)
    for ax in axes[2:]:
        ax.set_xlabel("t (s)")
    for ax in axes[::2]:
        ax.set_ylabel("|alpha| (rad)")
    fig.suptitle("Apollo velocity dispersion, N fitted to Appendix B (Figs 21-24)", fontsize=10)
    fig.tight_layout()
    return fig


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    _ranger_spinup(result)
    _spinup_cases(config, result)
    _spinup_limits(config, result)
    _spinup_profiles(config, result)
    n_fit = _calibrate_apollo(result)
    runs = _thrust_cases(config, result, n_fit)
    _ranger_variable_mass(config, result)
    _ranger_mass_budget(result)
    _scout(result)
    _zero_spin(config, result, n_fit)
    _yoyo(config, result)
    _nonrigid(result)
    _error_plan(config, result, runs)
    _capsule_budget(config, result)
    result.figures["ranger_k"] = _k_figure()
    result.figures["apollo_dispersion"] = _dispersion_figure(runs)
    return result
