"""Sizing the IOG (``arcsec size iog``): our search against the same search on python-control.

Both sides run :func:`design.sizing.size` on the IOG option (65 deg, telescope
gyros, interface 5-6) with the same grids, tolerances and margin floors; only
the evaluation of one design differs. Ours: the closed-loop state matrix of
``design.loops``, its eigenvalues, and the exact FOH crew-motion response
(:mod:`design.timeresponse`). Baseline: ``control.feedback`` of plant and
controller, ``control.poles`` and ``control.forced_response`` on the
simulation grid (the profile sampled on it). The margins are computed the same
way on both sides. Wall times are one run each (a search takes seconds); the
sensitivities are left out of the comparison (they add the same few
evaluations on both sides) and timed alone as a second row.
"""

from __future__ import annotations

import math
import time

import control
import numpy as np

import arcsec.design.sizing as sizing
from arcsec.design.loops import free_eigenvalue_count
from arcsec.plants.ips.sizing import SENSITIVITY_NAMES, size_option, sizing_for


def _control_evaluate(problem, bandwidth_hz, stiffness, with_margins=True, full=False):
    """:func:`design.sizing.evaluate` with python-control's feedback, poles, forced_response."""
    plant, loop = problem.build(bandwidth_hz, stiffness)
    closed = sizing.reference_closed_loop(plant, loop)
    poles = np.asarray(control.poles(closed))
    flexible = poles[np.argsort(np.abs(poles))][free_eigenvalue_count(plant, loop):]
    abscissa = float(np.max(flexible.real))
    if not abscissa < 0:
        return sizing.Evaluation(bandwidth_hz, stiffness, abscissa, math.inf, None,
                                 sizing.STABILITY)
    error = sizing.reference_error(problem, plant, closed, oversample=1)
    failed = None if error <= problem.requirement.limit_rad else sizing.REQUIREMENT
    margins = None
    if failed is None and with_margins and problem.floors is not None:
        margins = sizing.margins_of(plant, loop, problem.floors.break_points, full=full)
        failed = margins.failed(problem.floors)
    return sizing.Evaluation(bandwidth_hz, stiffness, abscissa, error, margins, failed)


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def cases() -> list[dict]:
    s = sizing_for("iog")
    ours_s, ours = _timed(lambda: size_option(s, ()))
    original = sizing.evaluate
    sizing.evaluate = _control_evaluate
    try:
        base_s, base = _timed(lambda: size_option(s, ()))
    finally:
        sizing.evaluate = original
    full_s, full = _timed(lambda: size_option(s, SENSITIVITY_NAMES))
    dev = max(abs(ours.bandwidth_hz / base.bandwidth_hz - 1),
              abs(ours.stiffness / base.stiffness - 1))
    return [
        {"benchmark": "sizing", "case": "size iog, no sensitivities", "arcsec_s": ours_s,
         "baseline": "python-control feedback/poles/forced_response", "baseline_s": base_s,
         "accuracy": f"answers agree to {dev:.1e} rel ({ours.evaluations} vs "
                     f"{base.evaluations} designs)"},
        {"benchmark": "sizing", "case": "size iog with 5 sensitivities (CLI)",
         "arcsec_s": full_s, "baseline": "-", "baseline_s": float("nan"),
         "accuracy": f"{full.bandwidth_hz:.4g} Hz, p = {full.stiffness:.4g}",
         "note": "what `arcsec size iog` computes; no python-control counterpart timed"},
    ]
