"""Physics invariants of the multibody assembler on random assemblies (hypothesis)."""

from __future__ import annotations

import numpy as np
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsec.plants.multibody import Assembly, rotation, skew


@st.composite
def assemblies(draw, constrained: bool):
    """A free-free chain of 2-5 random bodies joined by random isolator sets (and hinges)."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    n = draw(st.integers(2, 5))
    asm = Assembly("random")
    pos = np.zeros(3)
    for i in range(n):
        moments = rng.uniform(1.0, 10.0, 3)
        moments[2] = min(moments[2], moments[0] + moments[1])
        asm.add_body(f"b{i}", rng.uniform(1.0, 100.0), moments, pos.copy(),
                     rotation("xyz"[i % 3], rng.uniform(-1, 1)))
        pos = pos + rng.uniform(-2, 2, 3)
    for i in range(1, n):
        a, b = f"b{i - 1}", f"b{i}"
        center = 0.5 * (asm.body(a).position + asm.body(b).position)
        if constrained and i == n - 1:
            asm.add_hinge(f"h{i}", a, b, center)
            asm.add_rotational_spring(f"k{i}", a, b, rng.uniform(1, 50, 3), rng.uniform(0, 1, 3))
        else:
            offsets = rng.uniform(-0.5, 0.5, (3, 3))
            asm.add_isolator_set(f"s{i}", a, b, center, offsets,
                                 K=rng.uniform(10, 1000, 3), D=rng.uniform(0, 5, 3))
    asm.add_torque_input("internal", f"b{n - 1}", reaction="b0")
    asm.add_force_input("ext", "b0", asm.body("b0").position + rng.uniform(-1, 1, 3))
    return asm


def rigid_motions(asm: Assembly) -> np.ndarray:
    """The six rigid-body motions in full coordinates (3 translations, 3 rotations)."""
    cols = []
    for j in range(3):
        e = np.eye(3)[j]
        cols.append(np.concatenate([np.concatenate([e, np.zeros(3)]) for _ in asm.bodies]))
    for j in range(3):
        e = np.eye(3)[j]
        cols.append(np.concatenate([np.concatenate([-skew(b.position) @ e, e])
                                    for b in asm.bodies]))
    return np.column_stack(cols)


@settings(max_examples=25, deadline=None)
@given(assemblies(constrained=False))
def test_mass_and_stiffness_definiteness_and_six_rigid_modes(asm):
    model = asm.assemble()
    M, K = model.M, model.K
    assert np.allclose(M, M.T) and np.allclose(K, K.T, atol=1e-9 * np.abs(K).max())
    assert np.linalg.eigvalsh(M).min() > 0
    w = scipy.linalg.eigh(K, M, eigvals_only=True)
    assert w.min() > -1e-9 * w.max()
    assert model.n_rigid == 6
    assert np.sum(np.abs(w) < 1e-9 * w.max()) == 6


@settings(max_examples=25, deadline=None)
@given(assemblies(constrained=True))
def test_internal_forces_conserve_momentum(asm):
    """Springs, dampers and internal torques change neither linear nor angular momentum."""
    model = asm.assemble()
    U = rigid_motions(asm)
    # generalised forces of a full-coordinate motion u are u^T (N^T ...) in reduced form;
    # rigid motions lie in the range of N for a chain with a hinge (hinge keeps them)
    Z, *_ = np.linalg.lstsq(model.N, U, rcond=None)
    assert np.allclose(model.N @ Z, U, atol=1e-9)
    scale = max(np.abs(model.K).max(), 1.0)
    assert np.allclose(Z.T @ model.K, 0, atol=1e-9 * scale)
    assert np.allclose(Z.T @ model.D, 0, atol=1e-9 * max(np.abs(model.D).max(), 1.0))
    internal = [i for i, n in enumerate(model.inputs) if n.startswith("internal")]
    assert np.allclose(Z.T @ model.F[:, internal], 0, atol=1e-12)
    external = [i for i, n in enumerate(model.inputs) if n.startswith("ext")]
    assert not np.allclose(Z.T @ model.F[:, external], 0)


@settings(max_examples=20, deadline=None)
@given(assemblies(constrained=True))
def test_undamped_energy_is_conserved(asm):
    model = asm.assemble()
    n = len(model.coords)
    Minv = np.linalg.inv(model.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ model.K, np.zeros((n, n))]])
    rng = np.random.default_rng(0)
    x0 = rng.normal(size=2 * n)

    def energy(x):
        q, v = x[:n], x[n:]
        return 0.5 * v @ model.M @ v + 0.5 * q @ model.K @ q

    e0 = energy(x0)
    for t in (0.3, 1.7, 5.0):
        assert np.isclose(energy(scipy.linalg.expm(A * t) @ x0), e0, rtol=1e-8)
