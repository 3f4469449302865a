"""Loop margins against an independent brute-force reference.

The reference evaluates the loop in closed form from the modal parameters,
``L(jω) = K(jω) [1/(J s²) + Σ φ_k²/(J (s² + 2ζ w_k s + w_k²))]``, on a
2e5-point logarithmic grid (about 60 points per half-power bandwidth of a
ζ = 0.005 mode), and refines every sign change / maximum with plain
``np.linalg.solve(jωI - A, B)``. Nothing of ``design.freqresp`` is used.
"""

from __future__ import annotations

import json
import math
import warnings
from functools import cached_property

import control as ct
import numpy as np
import pytest
import scipy.optimize

from arcsec.design.controllers import pd_rolloff_controller
from arcsec.design.freqresp import SisoResponse
from arcsec.design.lti import RigidModeError
from arcsec.design.margins import UnstableLoopError, loop_at_a_time_margins, loop_margins
from arcsec.plants.modal import flexible_modal_plant

J = 100.0
ZETA = 0.005
REL = 1e-6


class FlexLoop:
    """PD/roll-off loop on a rigid body + n modes, with its closed-form response."""

    def __init__(self, n_modes: int):
        rng = np.random.default_rng(1)
        self.freqs = 5.0 * (1 + np.arange(n_modes) ** 1.3)
        self.phis = 0.3 * rng.uniform(0.5, 1.0, n_modes)
        self.K = pd_rolloff_controller(J, 0.5)
        G = flexible_modal_plant(J, self.freqs, ZETA, self.phis)
        self.L = self.K * G["angle", "torque"]
        self.A, self.B, self.C, self.D = (np.asarray(m) for m in
                                          (self.L.A, self.L.B, self.L.C, self.L.D))

    def analytic(self, w):
        s = 1j * np.asarray(w, dtype=float)
        G = 1 / (J * s**2)
        for f, phi in zip(self.freqs, self.phis, strict=True):
            wk = 2 * np.pi * f
            G = G + phi**2 / (J * (s**2 + 2 * ZETA * wk * s + wk**2))
        kp, kd = self.K.C[0]
        Ka, Kb = self.K.A[1]
        K = (kp + kd * s) * self.K.B[1, 0] / (s**2 - Kb * s - Ka)
        return K * G

    def solve(self, w: float) -> complex:
        n = self.A.shape[0]
        x = np.linalg.solve(1j * w * np.eye(n) - self.A, self.B)
        return complex((self.C @ x + self.D)[0, 0])

    @cached_property
    def margins(self):
        return loop_margins(self.L)

    @cached_property
    def reference_response(self):
        return self.analytic(REF_GRID)


@pytest.fixture(scope="module", params=[29, 99], ids=["60-state", "200-state"])
def flex(request):
    return FlexLoop(request.param)


@pytest.fixture(scope="module")
def small():
    return FlexLoop(5)


REF_GRID = np.geomspace(1e-2, 1e5, 200_000)


def reference_crossings(loop: FlexLoop):
    """(gain crossover, phase crossover) frequencies by brute force."""
    Lw = loop.reference_response

    def roots(values, fun):
        pos = values > 0
        idx = np.flatnonzero(pos[:-1] != pos[1:])
        return [scipy.optimize.brentq(fun, REF_GRID[i], REF_GRID[i + 1], xtol=1e-300,
                                      rtol=1e-13) for i in idx]

    wg = roots(np.log(np.abs(Lw)), lambda w: math.log(abs(loop.solve(w))))
    wp = [w for w in roots(Lw.imag, lambda w: loop.solve(w).imag) if loop.solve(w).real < 0]
    return np.array(wg), np.array(wp)


def reference_peak(loop: FlexLoop, gain):
    values = gain(loop.reference_response)
    i = int(np.argmax(values))
    res = scipy.optimize.minimize_scalar(lambda w: -gain(loop.solve(w)), method="bounded",
                                         bounds=(REF_GRID[i - 1], REF_GRID[i + 1]),
                                         options={"xatol": 1e-13 * REF_GRID[i]})
    return -res.fun, res.x


def test_closed_form_reference_matches_plain_solve(flex):
    w = np.geomspace(0.1, 2e4, 7)
    ref = np.array([flex.solve(x) for x in w])
    assert np.allclose(flex.analytic(w), ref, rtol=1e-9, atol=0)


def test_schur_response_matches_plain_solve_at_resonances(flex):
    resp = SisoResponse(flex.L)
    w = np.concatenate([2 * np.pi * flex.freqs * np.sqrt(1 - ZETA**2), [0.3, 3.0, 3e3]])
    ref = np.array([flex.solve(x) for x in w])
    assert np.allclose(resp(w), ref, rtol=1e-9, atol=0)
    assert abs(resp.at(w[0]) - ref[0]) <= 1e-9 * abs(ref[0])


def test_every_crossing_matches_brute_force(flex):
    m = flex.margins
    wg, wp = reference_crossings(flex)
    ours_g = np.array([c.freq_rad_s for c in m.gain_crossings])
    ours_p = np.array([c.freq_rad_s for c in m.phase_crossings])
    assert ours_g.size == wg.size and ours_p.size == wp.size
    assert np.allclose(ours_g, wg, rtol=1e-10, atol=0)
    assert np.allclose(ours_p, wp, rtol=1e-10, atol=0)
    for c, w in zip(m.phase_crossings, wp, strict=True):
        assert c.gain_margin == pytest.approx(1 / abs(flex.solve(w)), rel=REL)
    for c, w in zip(m.gain_crossings, wg, strict=True):
        pm = 180 + np.degrees(np.angle(flex.solve(w)))
        assert c.phase_margin_deg == pytest.approx(pm, rel=REL)
    assert m.gain_margin == pytest.approx(min(1 / abs(flex.solve(w)) for w in wp), rel=REL)


def test_peaks_match_brute_force(flex):
    m = flex.margins
    for peak, gain in [(m.ms, lambda v: np.abs(1 / (1 + v))),
                       (m.mt, lambda v: np.abs(v / (1 + v))),
                       (m.disk, lambda v: np.abs(1 / (1 + v) - 0.5))]:
        value, w = reference_peak(flex, gain)
        got = 1 / peak.alpha if peak is m.disk else peak.value
        assert got == pytest.approx(value, rel=1e-9)
        assert peak.freq_rad_s == pytest.approx(w, rel=1e-4)  # a flat maximum


def hamiltonian(loop: FlexLoop, gamma: float) -> np.ndarray:
    """Hamiltonian of M = S - 1/2: gamma is a singular value of M(jω) iff jω is an eigenvalue."""
    d = 1 + loop.D[0, 0]
    A = loop.A - loop.B @ loop.C / d
    B, C, D = loop.B / d, -loop.C / d, np.array([[1 / d - 0.5]])
    R = gamma**2 - D[0, 0] ** 2
    Ah = A + B @ D.T @ C / R
    return np.block([[Ah, B @ B.T / R], [-C.T @ (1 + D @ D.T / R) @ C, -Ah.T]])


def has_imaginary_eigenvalue(H: np.ndarray) -> bool:
    lam = np.linalg.eigvals(H)
    return bool(np.any(np.abs(lam.real) < 1e-5 * np.maximum(1.0, np.abs(lam))))


def test_disk_margin_is_the_exact_hinf_peak(flex):
    """The Hamiltonian test brackets ||S - 1/2||_inf = 1/alpha within 1e-6 relative."""
    gamma = 1 / flex.margins.disk.alpha
    assert has_imaginary_eigenvalue(hamiltonian(flex, gamma * (1 - 1e-6)))
    assert not has_imaginary_eigenvalue(hamiltonian(flex, gamma * (1 + 1e-6)))


def test_skewed_disk_margins_are_the_sensitivity_peaks(small):
    """σ = 1 measures |S| (alpha = 1/Ms), σ = -1 measures |S - 1| = |T| (alpha = 1/Mt)."""
    m = small.margins
    s_based = loop_margins(small.L, skew=1.0).disk
    t_based = loop_margins(small.L, skew=-1.0).disk
    assert s_based.alpha == pytest.approx(1 / m.ms.value, rel=1e-12)
    assert t_based.alpha == pytest.approx(1 / m.mt.value, rel=1e-12)
    ms = m.ms.value  # S-based disk: gains in [Ms/(Ms+1), Ms/(Ms-1)]
    assert s_based.gain_margin_lower == pytest.approx(ms / (ms + 1), rel=1e-12)
    assert s_based.gain_margin_upper == pytest.approx(ms / (ms - 1), rel=1e-12)


def test_disk_margin_matches_python_control(small):
    m = small.margins
    w = np.linspace(2.0, 3.5, 20_000)  # around the flat peak of |S - 1/2| at 2.6 rad/s
    dm, dgm, dpm = ct.disk_margins(small.L, w)
    assert m.disk.alpha == pytest.approx(dm, rel=1e-8) and m.disk.alpha <= dm
    assert min(-m.disk.gain_margin_db[0], m.disk.gain_margin_db[1]) == pytest.approx(dgm, rel=1e-7)
    assert m.disk.phase_margin_deg == pytest.approx(dpm, rel=1e-7)
    norm = ct.system_norm(ct.feedback(1, small.L) - 0.5, "inf", tol=1e-10, method="scipy")
    assert 1 / m.disk.alpha == pytest.approx(norm, rel=1e-8)


def test_small_model_matches_python_control_analytic_margins(small):
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(small.L)
    m = small.margins
    assert m.gain_margin == pytest.approx(gm, rel=1e-6)
    assert m.phase_margin_deg == pytest.approx(pm, rel=1e-6)
    assert m.gain_crossings[0].freq_rad_s == pytest.approx(wgc, rel=1e-6)


def test_python_control_analytic_margins_fail_on_flexible_models(flex):
    """Documents anchors §1.4: the polynomial path breaks from ~54 states up."""
    m = flex.margins
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            gm, pm, *_ = ct.stability_margins(flex.L)
        except np.linalg.LinAlgError:
            return
    assert not (math.isclose(gm, m.gain_margin, rel_tol=1e-6)
                and math.isclose(pm, m.phase_margin_deg, rel_tol=1e-6))


def test_delay_margin_puts_the_delayed_loop_on_minus_one(flex):
    m = flex.margins
    c = min(m.gain_crossings, key=lambda c: c.delay_margin_s)
    assert m.delay_margin_s == c.delay_margin_s
    delayed = flex.solve(c.freq_rad_s) * np.exp(-1j * c.freq_rad_s * m.delay_margin_s)
    assert abs(delayed + 1) < 1e-8


def test_result_objects_serialise(small):
    m = small.margins
    d = json.loads(json.dumps(m.to_dict()))
    assert d["stable"] is True and len(d["crossings"]) == len(m.crossings)
    table = m.table()
    assert list(table["kind"]).count("gain") == len(m.gain_crossings)
    assert {"freq_rad_s", "freq_hz", "phase_margin_deg", "gain_margin_db",
            "delay_margin_s"} <= set(table.columns)
    with pytest.raises(AttributeError):
        m.stable = False


def test_non_siso_loop_is_rejected():
    G = flexible_modal_plant(J, [5.0], ZETA, 0.2)
    with pytest.raises(ValueError, match="2 output"):
        loop_margins(G)
    with pytest.raises(ValueError, match="square"):
        loop_at_a_time_margins(G)


def test_unstable_loop_raises_unless_allowed(small):
    unstable = -1.0 * small.L  # positive feedback on a double integrator
    with pytest.raises(UnstableLoopError, match="unstable"):
        loop_margins(unstable)
    m = loop_margins(unstable, allow_unstable=True)
    assert not m.stable and m.closed_loop_abscissa > 0
    assert m.disk.alpha == 0 and m.delay_margin_s == 0


def test_rigid_modes_are_discounted_and_checked(small):
    """An uncontrollable integrator (free-floating momentum) stays at 0 in the closed loop."""
    n = small.A.shape[0]
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = small.A
    A[n, 0] = 1.0  # integrates the first state: observable nowhere, eigenvalue exactly 0
    B = np.vstack([small.B, [[0.0]]])
    C = np.hstack([small.C, [[0.0]]])
    free = (A, B, C, small.D)
    with pytest.raises(UnstableLoopError):
        loop_margins(free)
    m = loop_margins(free, n_rigid=1)
    assert m.stable
    assert m.gain_margin == pytest.approx(loop_margins(small.L).gain_margin, rel=1e-9)
    with pytest.raises(RigidModeError):
        loop_margins(free, n_rigid=2)
    with pytest.raises(ValueError, match="n_rigid"):
        loop_margins(free, n_rigid=-1)


def test_loop_at_a_time_matches_hand_built_broken_loops():
    """Two coupled axes: breaking loop i with loop j closed gives Lii - Lij Lji / (1 + Ljj).

    The crossings reported for each broken loop are checked on that formula,
    evaluated with python-control's frequency response of the 2x2 loop.
    """
    Jm = np.array([[100.0, 12.0], [12.0, 80.0]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 4))]])
    B = np.vstack([np.zeros((2, 2)), np.linalg.inv(Jm)])
    G = ct.ss(A, B, np.hstack([np.eye(2), np.zeros((2, 2))]), 0)
    K = ct.append(pd_rolloff_controller(100.0, 0.5), pd_rolloff_controller(80.0, 0.3))
    L = ct.ss(K * G, inputs=["roll", "pitch"], outputs=["roll_out", "pitch_out"])
    out = loop_at_a_time_margins(L)
    assert list(out) == ["roll", "pitch"]
    for i, name in enumerate(out):
        j = 1 - i
        m = out[name]
        assert m.stable and len(m.gain_crossings) >= 1 and len(m.phase_crossings) >= 1

        def broken(w, i=i, j=j):
            F = ct.frequency_response(L, [w]).complex[:, :, 0]
            return F[i, i] - F[i, j] * F[j, i] / (1 + F[j, j])

        for c in m.gain_crossings:
            value = broken(c.freq_rad_s)
            assert abs(value) == pytest.approx(1.0, rel=1e-9)
            assert c.phase_margin_deg == pytest.approx(180 + np.degrees(np.angle(value)),
                                                       rel=1e-9)
        for c in m.phase_crossings:
            value = broken(c.freq_rad_s)
            assert abs(value.imag) < 1e-9 * abs(value) and value.real < 0
            assert c.gain_margin == pytest.approx(1 / abs(value), rel=1e-9)
