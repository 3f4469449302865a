"""Exact FOH time responses: vs python-control, closed forms, jumps and off-grid knots."""

import control
import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from arcsec.design.timeresponse import (
    MODAL_COND_LIMIT,
    TimeResponse,
    foh_discretise,
    simulate_foh,
    simulate_profile,
)
from arcsec.plants.ips.crew import CrewMotionProfile

METHODS = ("modal", "sequential")


def random_stable(rng, n: int, m: int, p: int):
    """Dense random ``(A, B, C, D)`` with every eigenvalue real part <= -0.2."""
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.2) * np.eye(n)
    return A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))


def flexible(rng, n_modes: int = 10, zeta: float = 0.005):
    """Lightly damped modes 0.2-20 Hz in a dense random basis; 3 force inputs, 2 outputs."""
    w = 2 * np.pi * np.geomspace(0.2, 20.0, n_modes)
    blocks = [np.array([[0.0, wi], [-wi, -2 * zeta * wi]]) for wi in w]
    A = np.zeros((2 * n_modes, 2 * n_modes))
    for i, blk in enumerate(blocks):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = blk
    T = rng.standard_normal(A.shape)
    return (T @ A @ np.linalg.inv(T), T @ rng.standard_normal((2 * n_modes, 3)),
            rng.standard_normal((2, 2 * n_modes)) @ np.linalg.inv(T), np.zeros((2, 3)))


def peak_error(y, ref):
    return np.max(np.abs(y - ref)) / np.max(np.abs(ref))


# --- agreement with control.forced_response --------------------------------------------------

@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("method", METHODS)
def test_matches_forced_response_on_random_stable_systems(seed, method):
    rng = np.random.default_rng(seed)
    mats = random_stable(rng, n=4 + 2 * seed, m=2, p=3)
    t = np.arange(801) * 0.01
    u = np.column_stack([np.sin(1.3 * t) + 0.3 * rng.standard_normal(t.size),
                         np.cumsum(rng.standard_normal(t.size)) * 0.1])
    x0 = rng.standard_normal(mats[0].shape[0])
    ref = control.forced_response(control.ss(*mats), t, u.T, initial_state=x0,
                                  return_states=True)
    out = simulate_foh(mats, t, u, x0, method=method, return_states=True)
    assert out.method == method
    assert peak_error(out.y, ref.outputs.T) < 1e-9
    assert peak_error(out.x, ref.states.T) < 1e-9


@pytest.mark.parametrize("method", METHODS)
def test_matches_forced_response_on_lightly_damped_flexible_model(method):
    mats = flexible(np.random.default_rng(7))
    profile = CrewMotionProfile(shape="B", start_s=0.5)  # continuous, knots on the grid
    t = np.arange(10001) * 1e-3
    u = np.zeros((t.size, 3))
    u[:, 1] = profile.force(t)
    ref = control.forced_response(control.ss(*mats), t, u.T).outputs.T
    assert peak_error(simulate_foh(mats, t, u, method=method).y, ref) < 1e-9
    via_profile = simulate_profile(mats, profile, 10.0, 1e-3, (0, 1, 2), method=method)
    np.testing.assert_array_equal(via_profile.t, t)
    assert peak_error(via_profile.y, ref) < 1e-9


# --- closed forms ----------------------------------------------------------------------------

def ramp_into_first_order(tau: float, t: np.ndarray) -> np.ndarray:
    """``tau y' + y = t``, y(0) = 0."""
    return t - tau * (1 - np.exp(-t / tau))


@pytest.mark.parametrize("method", METHODS)
def test_ramp_into_first_order_is_exact_on_coarse_and_nonuniform_grids(method):
    tau = 0.7
    mats = ([[-1 / tau]], [[1 / tau]], [[1.0]], [[0.0]])
    coarse = np.arange(12) * 0.37
    rng = np.random.default_rng(3)
    ragged = np.concatenate([[0.0], np.cumsum(rng.choice([0.05, 0.2, 0.31], size=40))])
    for t in (coarse, ragged):
        out = simulate_foh(mats, t, t, method=method)
        np.testing.assert_allclose(out.y[:, 0], ramp_into_first_order(tau, t), rtol=1e-12,
                                   atol=1e-13)


def test_double_integrator_ramp_is_exact_and_uses_the_sequential_path():
    mats = ([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    t = np.linspace(0.0, 5.0, 26)
    p0, v0 = 0.4, -1.1
    out = simulate_foh(mats, t, t, x0=[p0, v0], return_states=True)
    assert out.method == "sequential"  # defective A: no modal basis
    np.testing.assert_allclose(out.y[:, 0], p0 + v0 * t + t**3 / 6, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out.x[:, 1], v0 + t**2 / 2, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="condition number"):
        simulate_foh(mats, t, t, method="modal")


@pytest.mark.parametrize("method", METHODS)
def test_repeated_time_is_an_exact_input_jump(method):
    tau = 0.5
    mats = ([[-1 / tau]], [[1 / tau]], [[1.0]], [[0.25]])
    t = np.concatenate([np.linspace(0, 1, 11), np.linspace(1, 3, 21)])  # 1.0 twice
    u = (np.arange(t.size) >= 11).astype(float)  # 0 up to the first 1.0, then 1
    out = simulate_foh(mats, t, u, method=method)
    expected = np.where(t >= 1, 1 - np.exp(-(t - 1) / tau), 0.0) + 0.25 * u
    np.testing.assert_allclose(out.y[:, 0], expected, atol=1e-13)
    assert out.y[10, 0] == 0.0 and out.y[11, 0] == pytest.approx(0.25)


def test_foh_discretise_van_loan_blocks():
    A, B = np.array([[-2.0]]), np.array([[3.0]])
    h = 0.4
    d = foh_discretise((A, B, [[1.0]], [[0.0]]), h)
    a = -2.0
    assert d.phi[0, 0] == pytest.approx(np.exp(a * h))
    # gamma1 = int_0^h e^{a s} (h - s)/h ds * b, gamma0 + gamma1 = int_0^h e^{a s} ds * b
    total = (np.exp(a * h) - 1) / a * 3.0
    g1 = (np.exp(a * h) - 1 - a * h) / (a**2 * h) * 3.0
    assert d.gamma1[0, 0] == pytest.approx(g1, rel=1e-13)
    assert d.gamma0[0, 0] + d.gamma1[0, 0] == pytest.approx(total, rel=1e-13)
    zero = foh_discretise((A, B, [[1.0]], [[0.0]]), 0.0)
    assert zero.phi[0, 0] == 1.0 and zero.gamma0[0, 0] == 0.0 and zero.gamma1[0, 0] == 0.0


# --- crew profile with knots between the samples ---------------------------------------------

def piecewise_ivp(mats, profile: CrewMotionProfile, t_eval: np.ndarray) -> np.ndarray:
    """Reference outputs by tight ODE integration restarted at every knot."""
    A, B, C, _ = (np.asarray(m, dtype=float) for m in mats)
    edges = np.unique(np.concatenate([[0.0], profile.breakpoints().t_s, [t_eval[-1]]]))
    x, ys = np.zeros(A.shape[0]), []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        mid = 0.5 * (lo + hi)
        f_lo = profile.force_vector(lo + 1e-12 * (mid - lo))  # this segment's linear piece
        slope = (profile.force_vector(mid) - f_lo) / (mid - lo)

        def rhs(t, x, lo=lo, f_lo=f_lo, slope=slope):
            return A @ x + B @ (f_lo + slope * (t - lo))

        inside = t_eval[(t_eval >= lo) & (t_eval < hi)]
        sol = solve_ivp(rhs, (lo, hi), x, t_eval=inside, rtol=1e-12, atol=1e-14,
                        method="DOP853")
        ys.append((C @ sol.y).T)
        x = solve_ivp(rhs, (lo, hi), x, rtol=1e-12, atol=1e-14, method="DOP853").y[:, -1]
    ys.append((C @ x)[None])
    return np.vstack(ys)


@pytest.mark.parametrize("shape", ("A", "B"))
def test_profile_with_knots_between_samples_is_exact(shape):
    mats = flexible(np.random.default_rng(11), n_modes=3, zeta=0.02)
    profile = CrewMotionProfile(shape=shape, start_s=0.5037, pulse_interval_s=0.8)
    dt, t_end = 0.05, 6.0
    out = simulate_profile(mats, profile, t_end, dt, (0, 1, 2))
    ref = piecewise_ivp(mats, profile, out.t)
    assert peak_error(out.y, ref) < 1e-8
    # sampling the force on the grid alone (no knots) is far off: the knots matter
    naive = simulate_foh(mats, out.t, out.u).y
    assert peak_error(naive, ref) > 1e-4


def test_profile_direction_names_and_jump_sample():
    mats = flexible(np.random.default_rng(2), n_modes=2)
    sys = control.ss(*mats, inputs=["Fx", "Fy", "Fz"], outputs=["ex", "ey"])
    profile = CrewMotionProfile(shape="A", direction=(0, 0, -2), start_s=1.0)
    out = simulate_profile(sys, profile, 6.0, 0.1, ("Fx", "Fy", "Fz"))
    assert out.output_names == ("ex", "ey") and out.input_names == ("Fx", "Fy", "Fz")
    np.testing.assert_array_equal(out.u[:, :2], 0.0)
    np.testing.assert_allclose(out.u[:, 2], -profile.force(out.t), atol=1e-15)
    jump = np.argmin(np.abs(out.t - profile.breakpoints().t_s[3]))
    assert out.u[jump, 2] == pytest.approx(1.0)  # value just after the 0 -> -B jump (dir -z)
    # same as simulating the grid with each jump written out as a repeated time
    knots = profile.breakpoints()
    left = np.flatnonzero(np.diff(knots.t_s) == 0)  # knot index of the value before each jump
    jumps = np.rint(knots.t_s[left] / 0.1).astype(int)
    idx = np.sort(np.concatenate([np.arange(out.t.size), jumps]))
    u = out.u[idx].copy()
    for k, j in zip(left, jumps, strict=True):  # first copy of a jump time: value before it
        u[np.searchsorted(idx, j)] = knots.force_n[k] * np.array(profile.direction)
    explicit = simulate_foh(sys, out.t[idx], u).y
    np.testing.assert_allclose(out.y, explicit[np.searchsorted(idx, np.arange(out.t.size),
                                                               side="right") - 1], atol=1e-14)
    with pytest.raises(ValueError, match="3 distinct"):
        simulate_profile(sys, profile, 6.0, 0.1, ("Fx", "Fy", "nope"))
    with pytest.raises(ValueError, match="before t = 0"):
        simulate_profile(sys, CrewMotionProfile(start_s=-0.1), 6.0, 0.1, (0, 1, 2))


def test_profile_outputs_simulate_only_the_channels_asked_for():
    mats = flexible(np.random.default_rng(5), n_modes=4)
    sys = control.ss(*mats, inputs=["Fx", "Fy", "Fz"], outputs=["ex", "ey"])
    profile = CrewMotionProfile(shape="A", direction=(0.6, 0.8, 0.0), start_s=0.7)
    every = simulate_profile(sys, profile, 8.0, 0.01, ("Fx", "Fy", "Fz"))
    one = simulate_profile(sys, profile, 8.0, 0.01, ("Fx", "Fy", "Fz"), outputs=("ey",))
    assert one.output_names == ("ey",) and one.input_names == ("Fx", "Fy", "Fz")
    np.testing.assert_array_equal(one.u, every.u)
    assert peak_error(one.y[:, 0], every.y[:, 1]) < 1e-12
    swapped = simulate_profile(sys, profile, 8.0, 0.01, (0, 1, 2), outputs=(1, 0))
    assert peak_error(swapped.y, every.y[:, ::-1]) < 1e-12
    with pytest.raises(ValueError, match="output channels of"):
        simulate_profile(sys, profile, 8.0, 0.01, (0, 1, 2), outputs=("ez",))


# --- result object and validation ------------------------------------------------------------

def test_states_outputs_and_dataframe():
    rng = np.random.default_rng(5)
    mats = random_stable(rng, 5, 2, 2)
    t = np.arange(101) * 0.02
    u = rng.standard_normal((t.size, 2))
    modal = simulate_foh(mats, t, u, return_states=True, method="modal")
    seq = simulate_foh(mats, t, u, return_states=True, method="sequential")
    assert isinstance(modal, TimeResponse)
    np.testing.assert_allclose(modal.x, seq.x, atol=1e-12 * np.max(np.abs(seq.x)))
    np.testing.assert_allclose(modal.y, modal.x @ mats[2].T + u @ mats[3].T, atol=1e-12)
    assert simulate_foh(mats, t, u).x is None
    df = modal.to_dataframe()
    assert df.index.name == "t_s" and len(df) == t.size
    assert list(df.columns) == ["y[0]", "y[1]", "u[0]", "u[1]"] + [f"x[{i}]" for i in range(5)]
    assert MODAL_COND_LIMIT >= 1e3


@pytest.mark.parametrize("bad", [
    {"t": [0.0, 0.2, 0.1]}, {"u": np.zeros((3, 2))}, {"x0": [1.0]}, {"method": "euler"},
    {"t": [0.0, np.nan, 1.0]},
])
def test_invalid_arguments_raise(bad):
    mats = random_stable(np.random.default_rng(0), 2, 1, 1)
    kwargs = {"t": [0.0, 0.1, 0.2], "u": np.zeros(3), **bad}
    with pytest.raises(ValueError):
        simulate_foh(mats, **kwargs)


def test_discrete_time_model_is_rejected():
    with pytest.raises(ValueError, match="continuous"):
        simulate_foh(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1), [0, 0.1], [0, 1])
    discrete = control.ss(np.eye(2) * 0.5, np.ones((2, 3)), np.ones((1, 2)), np.zeros((1, 3)),
                          dt=0.1)
    with pytest.raises(ValueError, match="continuous"):
        simulate_profile(discrete, CrewMotionProfile(), 1.0, 0.1, (0, 1, 2))


@pytest.mark.parametrize("length", [1, 2, 3, 7, 64, 161, 1000])
def test_linear_scan_equals_the_step_by_step_recurrence(length):
    """The prefix scan of the modal recurrences against extended-precision steps."""
    from arcsec.design.timeresponse import _linear_scan

    rng = np.random.default_rng(length)
    k = 12
    lam_h = -rng.uniform(0, 0.05, k) + 1j * rng.uniform(-1, 1, k)
    lam_h[:3] = -1e-9 + 1j * rng.uniform(-1e-3, 1e-3, 3)  # nearly undamped, slow
    z0 = rng.standard_normal(k) + 1j * rng.standard_normal(k)
    g = rng.standard_normal((k, length)) + 1j * rng.standard_normal((k, length))
    mu, z = np.exp(lam_h.astype(np.clongdouble)), z0.astype(np.clongdouble)
    ref = np.empty(g.shape, dtype=np.clongdouble)
    for j in range(length):
        z = mu * z + g[:, j]
        ref[:, j] = z
    scale = np.abs(ref).max(axis=1, keepdims=True)
    assert np.max(np.abs(_linear_scan(lam_h, z0, g) - ref) / scale) < 1e-14


@pytest.mark.parametrize("length", [1, 2, 5, 64, 161])
def test_matrix_scan_equals_the_step_by_step_recurrence(length):
    """The matrix prefix scan on a free block (Jordan blocks at the origin) and a stable one."""
    from arcsec.design.timeresponse import _matrix_scan

    rng = np.random.default_rng(length)
    free = np.diag(np.ones(5), 1)[:6, :6] * 0.3              # nilpotent: powers grow
    stable = rng.standard_normal((6, 6))
    stable -= (np.max(np.linalg.eigvals(stable).real) + 0.5) * np.eye(6)
    for A in (free, stable):
        phi = foh_discretise((A, np.ones((6, 1)), np.ones((1, 6)), np.zeros((1, 1))), 0.01).phi
        x0, w = rng.standard_normal(6), rng.standard_normal((length, 6))
        ref, x = np.empty((length, 6)), x0.astype(np.longdouble)
        for j in range(length):
            x = phi.astype(np.longdouble) @ x + w[j]
            ref[j] = x
        err = np.abs(_matrix_scan(phi, x0, w) - ref) / np.abs(ref).max(axis=0)
        assert err.max() < 1e-13


def test_modal_input_terms_equal_the_van_loan_exponential_per_mode():
    """``[W Gamma0, W Gamma1]`` from the phi functions against the Van Loan exponential of
    each mode (complex, as :func:`foh_discretise` forms it for a real model), over |lam h|
    from 1e-9 to 20 on both sides of the Taylor/closed-form switch at 1/2, and h = 0."""
    from arcsec.design.timeresponse import _modal_input_terms

    rng = np.random.default_rng(7)
    lam_h = np.geomspace(1e-9, 20.0, 40) * np.exp(1j * rng.uniform(0.5, 1.5, 40) * np.pi)
    lam_h[::5] = 1j * lam_h[::5].imag - 1e-7 * np.abs(lam_h[::5])  # lightly damped
    wb = rng.standard_normal((40, 2)) + 1j * rng.standard_normal((40, 2))
    for h in (0.37, 1.0):
        ours = _modal_input_terms(lam_h / h, h, wb)
        for i, z in enumerate(lam_h):
            E = scipy.linalg.expm(np.array([[z, h, 0], [0, 0, 1], [0, 0, 0]], dtype=complex))
            ref = np.concatenate([(E[0, 1] - E[0, 2]) * wb[i], E[0, 2] * wb[i]])
            assert np.max(np.abs(ours[i] - ref)) <= 1e-14 * np.abs(ref).max()
    assert not _modal_input_terms(lam_h, 0.0, wb).any()  # a jump: no input terms


@pytest.mark.parametrize("method", ["auto", "modal", "sequential"])
def test_a_fast_unstable_mode_that_is_not_excited_stays_zero(method):
    """exp(300 t) over 20 s overflows; its coordinate is never excited, so the response is
    the stable mode's 1 - exp(-t), finite (the scans' weights must not turn 0 into NaN)."""
    A, B, C, D = np.diag([-1.0, 300.0]), np.array([[1.0], [0.0]]), np.array([[1.0, 0.0]]), \
        np.zeros((1, 1))
    t = np.arange(4001) * 5e-3
    r = simulate_foh((A, B, C, D), t, np.ones(t.size), method=method)
    assert np.all(np.isfinite(r.y))
    assert np.max(np.abs(r.y[:, 0] - (1 - np.exp(-t)))) < 1e-13


@pytest.mark.parametrize("return_states", [False, True])
def test_sequential_path_equals_an_extended_precision_recurrence(return_states):
    """The sequential path (power tables on the free stretch; outputs only, or the states)
    against the FOH recursion stepped in long double with the same step matrices, on
    lightly damped modes in a dense random basis (large transients of the powers)."""
    A, B, C, D = flexible(np.random.default_rng(11), n_modes=20)
    t = np.arange(6001) * 2e-3
    u = np.zeros((t.size, 3))
    on = (t > 1.0) & (t < 2.2)
    u[on, 1] = 50 * np.sin(3 * t[on])
    y = simulate_foh((A, B, C, D), t, u, method="sequential", return_states=return_states).y
    d = foh_discretise((A, B, C, D), 2e-3)
    phi, g0, g1 = (m.astype(np.longdouble) for m in (d.phi, d.gamma0, d.gamma1))
    x, ref = np.zeros(A.shape[0], dtype=np.longdouble), np.zeros((t.size, 2))
    for k in range(t.size - 1):
        x = phi @ x + g0 @ u[k] + g1 @ u[k + 1]
        ref[k + 1] = C @ x
    assert peak_error(y, ref) < 3e-11  # 1.3e-11 (states) and 1.8e-11 (outputs only)


@pytest.mark.parametrize("length", [33, 200, 3160])
def test_squared_power_tables_equal_extended_precision_steps_on_a_free_block(length):
    """The split's free block (eigenvalues at the origin, upper triangular in orthonormal
    Schur coordinates): power tables by doubling against phi^j x stepped in long double."""
    from arcsec.design.timeresponse import _matrix_powers_times

    rng = np.random.default_rng(length)
    F = np.triu(rng.standard_normal((9, 9)), 1) * 0.3 + np.diag(rng.uniform(-1e-6, 1e-6, 9))
    phi = scipy.linalg.expm(F * 5e-3)
    x0 = rng.standard_normal(9)
    table, last = _matrix_powers_times(phi, x0, length, squaring=True)
    x, ref = x0.astype(np.longdouble), np.empty((length, 9), dtype=np.longdouble)
    for j in range(length):
        x = phi.astype(np.longdouble) @ x
        ref[j] = x
    scale = np.abs(ref).max()
    assert np.max(np.abs(table - ref)) < 1e-13 * scale
    np.testing.assert_array_equal(last, table[-1])
