"""Margins and loci on the real six-body IOG loop (69 states), against independent computations.

The loop: 2 Hz Table 2-4 gains on every telescope axis, second-order gyros on the
telescope, first-order gimbal torquers, broken at the x-axis torquer input with
the other two axes closed. References are plain ``numpy.linalg.solve`` on a dense
grid with Brent refinement (margins) and ``eig(A - k B C)`` (locus).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from arcsec.design.locus import root_locus
from arcsec.design.loops import (
    Gyro,
    LoopChannel,
    PointingLoop,
    Torquer,
    free_eigenvalue_count,
    loop_transfer,
)
from arcsec.design.lti import abcd
from arcsec.design.margins import loop_margins
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.registry import build_plant, plant_params


@pytest.fixture(scope="module")
def iog_loop():
    p = plant_params("iog")
    plant = build_plant("iog").to_statespace()
    J = p["inertia.J5"] + p["inertia.J6"]
    loop = PointingLoop(tuple(
        LoopChannel(f"telescope_omega_{a}", f"hinge_T{a}", table_gains(J[i], 2.0),
                    Gyro(25.0, 0.7), Torquer(40.0)) for i, a in enumerate("xyz")))
    L = loop_transfer(plant, loop, at="actuator", channel=0)
    A, B, C, D = abcd(L)
    n_free = free_eigenvalue_count(plant, loop)
    return L, (A, B, C, D), n_free


def _response(mats, w):
    A, B, C, D = mats
    n = A.shape[0]
    return np.array([(C @ np.linalg.solve(1j * x * np.eye(n) - A, B) + D)[0, 0] for x in w])


def test_loop_size(iog_loop):
    L, _, n_free = iog_loop
    assert L.nstates == 54 + 3 * 5
    assert n_free == 9   # 3 free vehicle rotations (Jordan pairs) + 3 integrated-gyro offsets


def test_margins_match_brute_force_grid(iog_loop):
    L, mats, n_free = iog_loop
    m = loop_margins(L, n_rigid=n_free)
    assert m.stable
    w = np.geomspace(1e-2, 1e3, 20000)
    mag = np.abs(_response(mats, w))
    idx = np.flatnonzero(np.diff(np.sign(mag - 1)))
    ref = [scipy.optimize.brentq(lambda x: abs(_response(mats, [x])[0]) - 1, w[i], w[i + 1],
                                 xtol=1e-13) for i in idx]
    ours = [c.freq_rad_s for c in m.gain_crossings]
    assert len(ours) == len(ref) >= 1
    assert ours == pytest.approx(ref, rel=1e-8)
    pm_ref = [180 + np.degrees(np.angle(_response(mats, [x])[0])) for x in ref]
    pm_ref = [((p + 180) % 360) - 180 for p in pm_ref]
    assert sorted(c.phase_margin_deg for c in m.gain_crossings) == pytest.approx(
        sorted(pm_ref), rel=1e-6)
    S = 1 / np.abs(1 + _response(mats, w))
    assert m.ms.value == pytest.approx(S.max(), rel=1e-4)      # grid max is a lower bound
    assert m.ms.value >= S.max() * (1 - 1e-12)


def test_locus_points_equal_eig(iog_loop):
    L, (A, B, C, D), n_free = iog_loop
    gains = np.array([0.3, 1.0, 2.5])
    locus = root_locus(L, gains=gains, max_step_deg=None, n_rigid=n_free)
    for k, poles in zip(locus.gains, locus.poles, strict=True):
        ref = np.linalg.eigvals(A - k * B @ np.linalg.solve(np.eye(1) + k * D, C))
        ref = ref[np.argsort(np.abs(ref))][n_free:]
        ours = np.sort_complex(poles)
        ref = np.sort_complex(ref)
        assert np.max(np.abs(ours - ref) / np.maximum(np.abs(ref), 1)) < 1e-9


def test_split_path_skips_the_full_eigendecomposition_of_a_singular_loop(monkeypatch):
    """Free modes make the closed loop singular: 'auto' splits first and decomposes only the
    rest block (from its Schur factor), instead of decomposing the whole (defective) matrix
    and discarding it."""
    import arcsec.design.timeresponse as tr
    from arcsec.plants.ips.crew import CrewMotionProfile
    from arcsec.plants.ips.loops import CREW_INPUTS, calibrated, closed_ips

    sizes = []
    decompose = tr._schur_modal_basis
    monkeypatch.setattr(tr, "_schur_modal_basis",
                        lambda T: sizes.append(T.shape[0]) or decompose(T))
    monkeypatch.setattr(tr, "_modal_basis", lambda A: pytest.fail("full modal basis taken"))
    cl = closed_ips("iog", {}, 2.0, calibrated())
    out = tr.simulate_profile(cl, CrewMotionProfile(amplitude_n=100.0), 2.0, 2e-3, CREW_INPUTS,
                              outputs=("los_theta_x",))
    assert out.method == "split"
    assert len(sizes) == 1 and sizes[0] < cl.A.shape[0]


def test_time_response_split_on_the_defective_six_body_loop():
    """The closed six-body loop is defective at the origin; 'split' stays exact and is chosen."""
    import control

    from arcsec.design.timeresponse import simulate_foh, simulate_profile
    from arcsec.plants.ips.crew import CrewMotionProfile
    from arcsec.plants.ips.loops import calibrated, closed_ips

    cl = closed_ips("iog", {}, 2.0, calibrated())
    names = list(cl.output_labels)
    rows = [names.index("los_theta_x"), names.index("los_theta_y")]
    mats = (cl.A, cl.B, cl.C[rows], cl.D[rows])
    ours = simulate_profile(mats, CrewMotionProfile(amplitude_n=100.0), 15.0, 2e-3, (0, 1, 2))
    assert ours.method == "split"
    ref = control.forced_response(control.ss(*mats), ours.t, ours.u.T).outputs.T
    same = simulate_foh(mats, ours.t, ours.u)
    assert np.max(np.abs(same.y - ref)) <= 1e-9 * np.max(np.abs(ref))
    states = simulate_foh(mats, ours.t[:2000], ours.u[:2000], return_states=True)
    seq = simulate_foh(mats, ours.t[:2000], ours.u[:2000], return_states=True,
                       method="sequential")
    assert np.max(np.abs(states.x - seq.x)) <= 1e-9 * np.max(np.abs(seq.x))


def test_reordered_schur_form_keeps_blocks_small_and_the_response_exact(iog_loop):
    """Identical filter poles on three channels and rigid-body zeros at both ends of LAPACK's
    Schur order would pull all but one row into one block; sorted by modulus the largest
    block is the rigid-body cluster with the slowest modes, and the response stays exact."""
    from arcsec.design.freqresp import SisoResponse, _block_diagonalize

    L, mats, _ = iog_loop
    A = mats[0]
    _, (s, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    T = scipy.linalg.schur(A * s[None, :] / s[:, None], output="complex")[0]
    assert np.diff(_block_diagonalize(T)[0]).max() > 40  # in LAPACK's order
    resp = SisoResponse(L)
    assert max(g[2] for g in resp._groups) <= 16
    # LU in these physical coordinates is itself only normwise accurate: about 1e-10 relative
    # near the slowest modes above 1 rad/s, and 1e-7 at 0.01 rad/s, where (jwI - A) of this
    # free-floating loop has a condition number near 1e8 (|L| ~ 1e7)
    poles = resp.poles[resp.poles.imag > 1.0]
    w = np.concatenate([np.geomspace(1.0, 1e3, 60), poles.imag, poles.imag * (1 + 1e-3)])
    ref = _response(mats, w)
    assert np.max(np.abs(resp(w) - ref) / np.abs(ref)) <= 1e-9
    fast = w >= 5.0
    assert np.max(np.abs(resp(w[fast]) - ref[fast]) / np.abs(ref[fast])) <= 1e-12


def test_zoomed_peaks_equal_a_zoom_on_exact_values_only(iog_loop):
    """The fallback zoom (dips and peaks Newton cannot bracket: this loop has 53) runs its
    first levels on the unrefined scan; its maxima equal an all-exact zoom's."""
    import arcsec.design.margins as margins
    from arcsec.design.freqresp import SisoResponse, zoomed_maxima

    L, _, n_free = iog_loop
    seen = []
    zoom = margins._zoomed_extrema

    def record(resp, lo, hi, value):
        out = zoom(resp, lo, hi, value)
        seen.append((resp, lo, hi, value, out))
        return out

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(margins, "_zoomed_extrema", record)
        loop_margins(L, n_rigid=n_free, n_grid=300)
    resp, lo, hi, value, ours = max(seen, key=lambda s: s[1].size)
    assert isinstance(resp, SisoResponse) and lo.size >= 20

    def exact(grid):
        v = resp(grid.ravel()).reshape(grid.shape)
        return np.vstack([value(j, v[j]) for j in range(grid.shape[0])])

    ref = zoomed_maxima(exact, np.column_stack((lo, hi)), levels=margins._ZOOM_LEVELS_FALLBACK)
    ours_v = np.array([value(j, resp(np.array([w])))[0] for j, w in enumerate(ours)])
    ref_v = np.array([value(j, resp(np.array([w])))[0] for j, w in enumerate(ref)])
    assert np.max(np.abs(ours_v - ref_v) / np.abs(ref_v)) <= 1e-12


def test_a_jordan_free_block_skips_the_modal_path_when_the_split_is_rejected(monkeypatch):
    """At 0.5 Hz the six-body loop's rest block is too ill-conditioned for the split
    (cond > 1e6) and its free block is a Jordan block of norm ~25, far above
    MODAL_COND_LIMIT^2 eps ||A||: 'auto' goes straight to the sequential path, without
    decomposing the whole matrix, and gives what method='sequential' gives."""
    import arcsec.design.timeresponse as tr
    from arcsec.plants.ips.crew import CrewMotionProfile
    from arcsec.plants.ips.loops import CREW_INPUTS, calibrated, closed_ips

    cl = closed_ips("iog", {}, 0.5, calibrated())
    profile = CrewMotionProfile(amplitude_n=100.0)
    monkeypatch.setattr(tr, "_modal_basis", lambda A: pytest.fail("full modal basis taken"))
    out = tr.simulate_profile(cl, profile, 3.0, 2e-3, CREW_INPUTS, outputs=("los_theta_x",))
    assert out.method == "sequential"
    ref = tr.simulate_profile(cl, profile, 3.0, 2e-3, CREW_INPUTS, outputs=("los_theta_x",),
                              method="sequential")
    np.testing.assert_array_equal(out.y, ref.y)
