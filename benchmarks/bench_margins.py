"""Loop margins: ``design.margins.loop_margins`` vs python-control's margins.

Models as in ``bench_locus`` (62- and 202-state flexible loops, zeta = 0.005).
Baselines: ``control.stability_margins(L)`` (analytic, polynomial based),
``control.stability_margins(control.frd(L, w))`` and
``control.disk_margins(L, w)`` on a 2000-point logarithmic grid 0.1..1e4 rad/s
(the FRD evaluation is part of the baseline's cost). Accuracy is the relative
error of the gain margin, phase margin and disk margin against a reference
refined with plain ``numpy.linalg.solve(jωI - A, B)`` responses (Brent on the
phase/gain crossing, bounded search on ``|S - 1/2|``). ``loop_margins``
reports every crossing (the column counts them), the delay margin and Ms/Mt
on top. Per-design cost is given in units of one ``eigvals`` of the
closed-loop matrix (target <= 10x), timed in alternation with it. Times: best of
three.
"""

from __future__ import annotations

import math
import warnings

import control
import numpy as np
import scipy.optimize
from timing import best_of as _best_of
from timing import ratio_to_floor

from arcsec.design.controllers import pd_rolloff_controller
from arcsec.design.margins import loop_margins
from arcsec.plants.modal import benchmark_plant

OMEGA = np.geomspace(1e-1, 1e4, 2000)


def _reference(L, margins) -> dict:
    """GM, PM and disk alpha re-refined around our crossings with plain dense solves."""
    n = L.nstates

    def resp(w):
        return complex((L.C @ np.linalg.solve(1j * w * np.eye(n) - L.A, L.B))[0, 0])

    def bracket(w):
        return w * (1 - 1e-6), w * (1 + 1e-6)

    pc = min((c for c in margins.phase_crossings if c.gain_margin > 1),
             key=lambda c: c.gain_margin)
    w_pc = scipy.optimize.brentq(lambda w: resp(w).imag, *bracket(pc.freq_rad_s), rtol=1e-14)
    gc = min(margins.gain_crossings, key=lambda c: abs(c.phase_margin_deg))
    w_gc = scipy.optimize.brentq(lambda w: abs(resp(w)) - 1, *bracket(gc.freq_rad_s), rtol=1e-14)
    disk = scipy.optimize.minimize_scalar(lambda w: -abs(1 / (1 + resp(w)) - 0.5),
                                          bounds=(margins.disk.freq_rad_s * 0.99,
                                                  margins.disk.freq_rad_s * 1.01),
                                          method="bounded", options={"xatol": 1e-12})
    return {"gm": 1 / abs(resp(w_pc)), "pm": 180 + math.degrees(np.angle(resp(w_gc))),
            "alpha": -1 / disk.fun}


def _err(value, ref) -> str:
    return f"{abs(value - ref) / abs(ref):.0e}"


def cases() -> list[dict]:
    rows = []
    for n_modes in (29, 99):
        L = pd_rolloff_controller(100.0, 0.5) * benchmark_plant(n_modes)["angle", "torque"]
        label = f"{L.nstates}-state"
        A_cl = control.feedback(L, 1).A
        t_ours, t_eig, m = ratio_to_floor(lambda L=L: loop_margins(L),
                                          lambda a=A_cl: np.linalg.eigvals(a))
        ref = _reference(L, m)
        ours = (f"arcsec GM/PM/DM err {_err(m.gain_margin, ref['gm'])}/"
                f"{_err(m.phase_margin_deg, ref['pm'])}/{_err(m.disk.alpha, ref['alpha'])}")
        note = (f"{t_ours / t_eig:.0f}x one eigvals(A_cl) ({t_eig * 1e3:.1f} ms); "
                f"{len(m.gain_crossings)} gain + {len(m.phase_crossings)} phase crossings, "
                f"delay margin {m.delay_margin_s:.4f} s")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                t_an, an = _best_of(lambda L=L: control.stability_margins(L))
                an_acc = f"control GM/PM err {_err(an[0], ref['gm'])}/{_err(an[1], ref['pm'])}"
            except Exception as exc:  # python-control's failure is the measurement
                t_an, an_acc = float("nan"), f"control fails ({type(exc).__name__})"
            t_frd, fr = _best_of(lambda L=L: control.stability_margins(control.frd(L, OMEGA)))
            t_dm, dm = _best_of(lambda L=L: control.disk_margins(L, OMEGA))
        frd_acc = f"control GM/PM err {_err(fr[0], ref['gm'])}/{_err(fr[1], ref['pm'])}"
        rows += [
            {"benchmark": "margins", "case": f"{label} vs analytic", "arcsec_s": t_ours,
             "baseline": "stability_margins(L)", "baseline_s": t_an,
             "accuracy": f"{ours} | {an_acc}", "note": note,
             "eig_ratio": t_ours / t_eig, "eig_s": t_eig, "target": 10},
            {"benchmark": "margins", "case": f"{label} vs frd 2000 w", "arcsec_s": t_ours,
             "baseline": "stability_margins(frd)", "baseline_s": t_frd,
             "accuracy": f"{ours} | {frd_acc}"},
            {"benchmark": "disk margin", "case": f"{label} vs 2000 w", "arcsec_s": t_ours,
             "baseline": "disk_margins(L, w)", "baseline_s": t_dm,
             "accuracy": f"arcsec err {_err(m.disk.alpha, ref['alpha'])} | "
                         f"control err {_err(dm[0], ref['alpha'])}"},
        ]
    return rows
