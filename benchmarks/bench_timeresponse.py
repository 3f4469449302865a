"""Crew-motion time response: exact FOH (``design.timeresponse``) vs ``control.forced_response``.

A 20 s response at 1 kHz (20001 samples) of a 70-state lightly damped model to
the crew-motion profile (a = 0.8 s, along y), shapes A and B. Both sides
compute the same FOH recursion; ours propagates modally and forms the outputs
only, python-control steps the states with three matrix-vector products per
sample. Wall times are the best of three in this process, discretisation and
eigen-decomposition included.

:func:`profile_case` takes any ``(A, B, C, D)`` whose first three inputs are
the force components, so other models (e.g. the six-body IOG loop) can be
added as further rows of :func:`cases`.
"""

from __future__ import annotations

import control
import numpy as np
from timing import best_of as _best_of

from arcsec.design.timeresponse import simulate_foh, simulate_profile
from arcsec.plants.ips.crew import CrewMotionProfile

T_END_S = 20.0
DT_S = 1e-3


def flexible_model(n_modes: int = 35, seed: int = 0):
    """Stable lightly damped ``(A, B, C, D)``: ``n_modes`` modes 0.1-50 Hz, zeta 0.005-0.05.

    Modal blocks in (q, dq/dt / w) coordinates are mixed by a dense random basis;
    3 force inputs, 2 line-of-sight outputs.
    """
    rng = np.random.default_rng(seed)
    w = 2 * np.pi * np.geomspace(0.1, 50.0, n_modes)
    zeta = rng.uniform(0.005, 0.05, n_modes)
    n = 2 * n_modes
    A = np.zeros((n, n))
    for i, (wi, zi) in enumerate(zip(w, zeta, strict=True)):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, wi], [-wi, -2 * zi * wi]]
    T = rng.standard_normal((n, n))
    B = T @ rng.standard_normal((n, 3))
    C = np.linalg.solve(T.T, rng.standard_normal((2, n)).T).T
    return T @ A @ np.linalg.inv(T), B, C, np.zeros((2, 3))


def _rel_error(y: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(y - ref)) / np.max(np.abs(ref)))


def profile_case(mats, label: str, profile: CrewMotionProfile | None = None) -> dict:
    """Benchmark row for the crew-motion response of ``mats = (A, B, C, D)``.

    The accuracy compares both methods on the same sampled input. For a
    profile with jumps (shape A) ours honours the jumps exactly while
    ``forced_response`` ramps each over one step; the note gives that difference.
    """
    profile = profile or CrewMotionProfile()
    sys = control.ss(*mats)
    ours_s, ours = _best_of(lambda: simulate_profile(mats, profile, T_END_S, DT_S, (0, 1, 2)))
    base_s, base = _best_of(lambda: control.forced_response(sys, ours.t, ours.u.T))
    ref = base.outputs.T
    same_input = simulate_foh(mats, ours.t, ours.u).y
    note = (f"{mats[0].shape[0]} states, {ours.t.size} samples, {ours.method} propagation, "
            "outputs only")
    if profile.shape == "A":
        note += (f"; with its jumps exact ours differs from the baseline by "
                 f"{_rel_error(ours.y, ref):.1e} of peak (baseline ramps each jump over 1 step)")
    return {
        "benchmark": "timeresponse",
        "case": label,
        "arcsec_s": ours_s,
        "baseline": "control.forced_response",
        "baseline_s": base_s,
        "accuracy": f"max|dy|/peak = {_rel_error(same_input, ref):.1e}",
        "note": note,
    }


def cases() -> list[dict]:
    model = flexible_model()
    return [profile_case(model, f"crew {shape}, 70-state flexible, 20 s",
                         CrewMotionProfile(shape=shape)) for shape in ("A", "B")] + [
        six_body_case()]


def six_body_case() -> dict:
    """The closed-loop six-body IOG (2 Hz, calibrated sensors), line-of-sight outputs."""
    from arcsec.plants.ips.loops import calibrated, closed_ips

    sa = calibrated()
    cl = closed_ips("iog", {}, 2.0, sa)
    names = list(cl.output_labels)
    rows = [names.index("los_theta_x"), names.index("los_theta_y")]
    mats = (cl.A, cl.B, cl.C[rows], cl.D[rows])
    return profile_case(mats, f"crew A, six-body IOG {cl.nstates}-state, 20 s",
                        sa.profile((0.0, 1.0, 0.0)))
