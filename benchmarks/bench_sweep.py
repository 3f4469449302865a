"""A sweep of 100 IOG designs: stability and peak crew-motion error per design.

Designs: loop bandwidth 0.5-3 Hz (100 values) on the six-body IOG at 0 deg with
the calibrated gyro and torquer dynamics. Per design arcsec closes the loop
by matrix algebra (``design.loops.closed_loop_matrices``), takes
the eigenvalues and simulates 20 s at 200 Hz by the exact FOH recursion.
The python-control baseline closes the same loop with ``control.feedback``,
takes ``control.poles`` and runs ``control.forced_response`` on the same
input samples. The per-design cost is also given as a multiple of one
``numpy.linalg.eigvals`` of the closed-loop matrix, the practical floor.
"""

from __future__ import annotations

import control
import numpy as np
from timing import best_of, ratio_to_floor

from arcsec.design.loops import close_loop, closed_loop_matrices
from arcsec.design.timeresponse import simulate_profile
from arcsec.plants.ips.loops import calibrated, gimbal_loop
from arcsec.plants.registry import build_plant, plant_params

BANDWIDTHS_HZ = np.linspace(0.5, 3.0, 100)
T_END_S, DT_S = 20.0, 5e-3


def _setup():
    sa = calibrated()
    p = plant_params("iog")
    plant = build_plant("iog").to_statespace()
    names = list(plant.output_labels)
    los = [names.index("los_theta_x"), names.index("los_theta_y")]
    return sa, p, plant, los


def _ours(sa, p, plant, los):
    peaks, stable = [], []
    for f in BANDWIDTHS_HZ:
        A, B, C, D = closed_loop_matrices(plant, gimbal_loop(p, f, sa))
        stable.append(bool(np.max(np.linalg.eigvals(A).real) < 1e-6))
        r = simulate_profile((A, B, C[los], D[los]), sa.profile((0, 1, 0)),
                             T_END_S, DT_S, (0, 1, 2))  # crew_F* lead the inputs
        peaks.append(np.max(np.linalg.norm(r.y, axis=1)))
    return np.array(peaks), stable, r


def _baseline(sa, p, plant, los, t, u):
    peaks, stable = [], []
    iu = [list(plant.input_labels).index(f"hinge_T{a}") for a in "xyz"]
    iy = [list(plant.output_labels).index(f"telescope_omega_{a}") for a in "xyz"]
    for f in BANDWIDTHS_HZ:
        loop = gimbal_loop(p, f, sa)
        K = control.append(*[control.ss(*c.chain()) for c in loop.channels])
        pick_y = np.eye(plant.noutputs)[iy]          # 3 x ny: the sensed rates
        put_u = np.eye(plant.ninputs)[:, iu]         # nu x 3: the torquer inputs
        Kfull = control.ss(K.A, K.B @ pick_y, put_u @ K.C, put_u @ K.D @ pick_y)
        cl = control.feedback(plant, Kfull)
        stable.append(bool(np.max(control.poles(cl).real) < 1e-6))
        y = control.forced_response(cl[los, :], t, u.T).outputs
        peaks.append(np.max(np.linalg.norm(y, axis=0)))
    return np.array(peaks), stable


def cases() -> list[dict]:
    sa, p, plant, los = _setup()
    cl = close_loop(plant, gimbal_loop(p, 2.0, sa))
    t_ours, t_eig, (peaks, stable, last) = ratio_to_floor(
        lambda: _ours(sa, p, plant, los), lambda: np.linalg.eigvals(cl.A), repeats=2)
    t_base, (base_peaks, base_stable) = best_of(
        lambda: _baseline(sa, p, plant, los, last.t, last.u), repeats=2)
    return [{
        "benchmark": "design sweep",
        "case": "100 IOG designs, 20 s at 200 Hz",
        "arcsec_s": t_ours, "baseline": "feedback+poles+forced_resp", "baseline_s": t_base,
        "accuracy": f"peak rel. diff {np.max(np.abs(peaks - base_peaks) / base_peaks):.1e}, "
                    f"stability agrees: {stable == base_stable}",
        "note": f"per design {t_ours / BANDWIDTHS_HZ.size * 1e3:.1f} ms = "
                f"{t_ours / BANDWIDTHS_HZ.size / t_eig:.0f}x one eigvals of the "
                f"{cl.nstates}-state closed loop ({t_eig * 1e3:.2f} ms); the baseline input "
                "is sampled (jumps ramp over one step), ours exact",
        "eig_ratio": t_ours / BANDWIDTHS_HZ.size / t_eig, "eig_s": t_eig, "target": 10}]
