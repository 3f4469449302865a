"""Root locus: eigenvalue-based ``design.locus.root_locus`` vs ``control.root_locus_map``.

Models: the flexible benchmark family (J = 100 kg·m², zeta = 0.005 modes from
5 Hz, ``plants.modal.benchmark_plant``) with 29 and 99 modes under the PD +
roll-off controller (0.5 Hz crossover), i.e. 62- and 202-state loops. Each
side computes the closed-loop poles at the same 1000 gains (1e-2..1e2). The
accuracy is the largest relative pole error, after optimal matching, against
``numpy.linalg.eigvals(A - k B C)`` at every 50th gain; python-control finds
polynomial roots. The per-gain cost is given in units of one ``eigvals`` of
the 0 dB closed-loop matrix (target <= 1.2x; ours reduces the rank-one gain
family to Hessenberg form once and runs one Hessenberg QR per gain). The
note also times the adaptive mode, where ``root_locus`` chooses its own gains
(2° steps, branch-safe) over the same range. Times: best of three.
"""

from __future__ import annotations

import warnings

import control
import numpy as np
import scipy.optimize
from timing import best_of as _best_of
from timing import ratio_to_floor

from arcsec.design.controllers import pd_rolloff_controller
from arcsec.design.locus import root_locus
from arcsec.plants.modal import benchmark_plant

GAINS = np.geomspace(1e-2, 1e2, 1000)


def _pole_error(L, gains, loci) -> float:
    worst = 0.0
    for k, poles in list(zip(gains, loci, strict=True))[::50]:
        ref = np.linalg.eigvals(L.A - k * L.B @ L.C)
        cost = np.abs(np.asarray(poles)[:, None] - ref[None, :])
        rows, cols = scipy.optimize.linear_sum_assignment(cost)
        worst = max(worst, float(np.max(cost[rows, cols] / np.maximum(1.0, np.abs(ref[cols])))))
    return worst


def cases() -> list[dict]:
    rows = []
    for n_modes in (29, 99):
        L = pd_rolloff_controller(100.0, 0.5) * benchmark_plant(n_modes)["angle", "torque"]
        label = f"{L.nstates}-state"
        A_cl = L.A - L.B @ L.C
        t_ours, t_eig, ours = ratio_to_floor(lambda L=L: root_locus(L, GAINS, max_step_deg=None),
                                             lambda a=A_cl: np.linalg.eigvals(a))
        err_ours = _pole_error(L, ours.gains, ours.poles)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t_ct, theirs = _best_of(lambda L=L: control.root_locus_map(L, GAINS))
            ct_acc = f"control err {_pole_error(L, GAINS, theirs.loci):.1e}"
        except Exception as exc:  # python-control's failure is the measurement
            t_ct, ct_acc = float("nan"), f"control fails ({type(exc).__name__})"
        t_adapt, adaptive = _best_of(lambda L=L: root_locus(L, k_min=1e-2, k_max=1e2))
        rows.append({
            "benchmark": "root locus", "case": f"{label}, 1000 gains", "arcsec_s": t_ours,
            "baseline": "control.root_locus_map", "baseline_s": t_ct,
            "accuracy": f"arcsec err {err_ours:.1e} | {ct_acc}",
            "note": f"per gain {t_ours / GAINS.size / t_eig:.2f}x one eigvals(A_cl) "
                    f"({t_eig * 1e3:.2f} ms); adaptive 1e-2..1e2: {adaptive.gains.size} gains "
                    f"in {t_adapt * 1e3:.0f} ms ({t_adapt / adaptive.gains.size / t_eig:.2f}x "
                    f"eigvals per gain), resolved={adaptive.resolved}",
            "eig_ratio": t_ours / GAINS.size / t_eig, "eig_s": t_eig, "target": 1.2})
    return rows
