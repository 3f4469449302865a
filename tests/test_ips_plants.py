"""Seed 000 results that the assembled plants must reproduce (section 2, Table 3-1, 6-1)."""

from __future__ import annotations

import numpy as np
import pytest

from arcsec.design.gains import PIDGains
from arcsec.design.loops import LoopChannel, PointingLoop, close_loop
from arcsec.design.structure import block_containing, coupled_sets, triangular_blocks
from arcsec.plants.ips.weights import system_weight_kg
from arcsec.plants.registry import build_plant, plant_params
from arcsec.plants.units import ureg

TWO_PI = 2 * np.pi


def full_term(model, term):
    """A connection's stiffness in full coordinates (undo the constraint reduction)."""
    return model.K_terms[term], model.D_terms[term]


@pytest.fixture(scope="module")
def iog():
    return build_plant("iog")


def test_state_counts(iog):
    assert len(iog.states) == 54  # 27 DOF (ref. 2.2)
    assert iog.n_rigid == 6       # 3 free vehicle rotations + 3 free gimbal rotations
    assert len(build_plant("fp").states) == 30


def test_h4_translational_suspension_bracket(iog):
    """H4: (1/2pi) sqrt(4K34/m4) = 1.14 Hz and (1/2pi) sqrt(4K34/(m4+m5+m6)) = 0.30 Hz."""
    K = iog.K_terms["suspension_34"]
    i = iog.coords.index("pedestal_y")
    k_total = K[i, i]                      # total translational stiffness the assembler built
    assert k_total == pytest.approx(1.0e4, rel=1e-12)
    masses = {b: iog.M_full[6 * j, 6 * j] for j, b in enumerate(
        ("orbiter", "pallet_a", "pallet_b", "pedestal", "gimbal", "telescope"))}
    upper = np.sqrt(k_total / masses["pedestal"]) / TWO_PI
    carried = masses["pedestal"] + masses["gimbal"] + masses["telescope"]
    lower = np.sqrt(k_total / carried) / TWO_PI
    assert upper == pytest.approx(1.14, rel=0.01)
    # the seed states "0.3 Hz" (one figure, L2690); the exact value 0.2967 Hz rounds to it
    assert round(lower, 2) == 0.30
    assert lower == pytest.approx(0.2967, rel=1e-3)


def test_isolator_pattern_gives_table_rotational_stiffness(iog):
    """Eq (55): k34 = 625, 625, 1250 N m/rad and d34 = 66.9, 66.9, 133.8 (Table 2-1)."""
    K, D = full_term(iog, "suspension_34")
    asm_rot = [iog.coords.index(f"pedestal_r{a}") for a in "xyz"]
    trans = [iog.coords.index(f"pedestal_{a}") for a in "xyz"]
    # rotation about the centre of elasticity: remove the translational coupling
    e = np.array([0, 0, -0.375])
    from arcsec.plants.multibody import skew
    T = np.zeros((len(iog.coords), 3))
    T[asm_rot] = np.eye(3)
    T[trans] = skew(e)  # CM motion of a rotation about E: theta x (c - E) = skew(e) theta
    assert np.diag(T.T @ K @ T) == pytest.approx([625, 625, 1250], rel=1e-12)
    assert np.diag(T.T @ D @ T) == pytest.approx([67.0, 67.0, 134.0], rel=2e-3)


@pytest.mark.parametrize("name, key, formula", [
    ("iog", "interface_12.K_per_hz2", lambda p: (p["mass.m2"] + p["mass.m3"]) / 4 * TWO_PI**2),
    ("iog", "interface_23.K_per_hz2", lambda p: p["mass.m3"] / 4 * TWO_PI**2),
    ("iog", "interface_56.k_per_hz2", lambda p: p["inertia.J6"] * TWO_PI**2),
    ("iog", "interface_23.d_per_hz", lambda p: 0.02 * p["inertia.J3"] * TWO_PI),
    ("sepb", "interface_34.K_per_hz2",
     lambda p: (p["mass.m4"] + p["mass.m5"] + p["mass.m6"]) / 4 * TWO_PI**2),
    ("sepb", "interface_56.k_per_hz2", lambda p: p["inertia.J6"] * TWO_PI**2),
])
def test_table_coefficients_follow_their_formulas(name, key, formula):
    """The tables' per-Hz coefficients agree with their printed formulas (checks the OCR fixes)."""
    p = plant_params(name)
    value = np.asarray(p[key])
    assert value == pytest.approx(np.broadcast_to(formula(p), value.shape), rel=5e-3)


def test_floated_pallet_suspension_near_0p1_hz():
    """Table 2-3: suspension modes in the vicinity of 0.1 Hz with damping ratio ~0.1 at 0.1 Hz."""
    modes = build_plant("fp").mode_table()
    susp = modes[(modes.freq_hz > 0) & (modes.freq_hz < 1)]
    assert len(susp) == 6
    assert susp.freq_hz.min() > 0.06 and susp.freq_hz.max() == pytest.approx(0.1, rel=0.02)
    # D/K was set for zeta = 0.1 at 0.1 Hz, i.e. damping proportional to frequency
    assert np.allclose(susp.damping / susp.freq_hz, 0.1 / 0.1, rtol=0.02)


@pytest.mark.parametrize("name, seed_kg, seed_lb", [
    ("iog", 488, 1076), ("sepb", 962, 2121), ("fp", 932.1, 2055)])
def test_table_6_1_weights(name, seed_kg, seed_lb):
    total = system_weight_kg(plant_params(name))["total"]
    assert total == pytest.approx(seed_kg, rel=1e-3)
    assert ureg.Quantity(total, "kg").to("lb").magnitude == pytest.approx(seed_lb, rel=1e-3)


# ------------------------------------------------------------------ two-body model (H7)

@pytest.fixture(scope="module")
def two_body_closed():
    p = plant_params("iog-two-body")
    model = build_plant("iog-two-body")
    loop = PointingLoop(tuple(
        LoopChannel(f"telescope_omega_{a}", f"hinge_T{a}",
                    PIDGains(p["control.K_R"][i], p["control.K_P"][i], p["control.K_I"][i]))
        for i, a in enumerate("xyz")))
    return model, close_loop(model.to_statespace(), loop)


def _bracket(model, cl, block_state, mass_coords):
    block = block_containing(triangular_blocks(cl.A, cl.state_labels), block_state)
    idx = [model.coords.index(c) for c in mass_coords]
    lead = np.linalg.det(model.M[np.ix_(idx, idx)])
    return lead * block.monic_poly, block


def test_eq44_bracket_1(two_body_closed):
    model, cl = two_body_closed
    poly, block = _bracket(model, cl, "pedestal_ry", ["pedestal_ry", "pedestal_x"])
    seed = [2.18e5, 1.894e6, 1.774e7, 1.338e6, 6.25e6]   # eq (44), L3091-3093
    assert poly == pytest.approx(seed, rel=2e-3)
    assert sorted(block.states) == sorted(["pedestal_x", "pedestal_ry", "pedestal_x_dot",
                                           "pedestal_ry_dot"])


def test_eq44_bracket_2(two_body_closed):
    model, cl = two_body_closed
    poly, _ = _bracket(model, cl, "pedestal_z", ["telescope_ry", "pedestal_z"])
    seed = [7.77e6, 6.882e7, 3.352e8, 5.902e8, 8.185e8, 1.105e9]  # eq (44), L3100
    assert poly == pytest.approx(seed, rel=2e-3)


def test_h7_roots(two_body_closed):
    """H7: +0.0184 +- j1.621 (unstable), -2, -0.0189 +- j0.596, -4.325 +- j7.874."""
    _, cl = two_body_closed
    lam = np.linalg.eigvals(cl.A)
    for seed, tol in [(0.0184 + 1.621j, 0.003), (-2.0, 0.002), (-0.0189 + 0.596j, 0.002),
                      (-4.325 + 7.874j, 0.003)]:
        nearest = lam[np.argmin(np.abs(lam - seed))]
        assert abs(nearest - seed) < tol, (seed, nearest)
    assert lam.real.max() == pytest.approx(0.0186, abs=3e-4)  # unstable, as the seed says


def test_two_body_splits_into_the_seeds_sets(two_body_closed):
    """Set 1 (theta1y, theta2y, eps_x, eps_z) is decoupled; theta1z is its own block."""
    _, cl = two_body_closed
    sets = coupled_sets(cl.A, cl.state_labels)
    set1 = block_containing(sets, "telescope_ry")
    coords = {s for s in set1.states if not s.endswith("_dot") and not s.startswith("ctrl")}
    assert coords == {"pedestal_ry", "telescope_ry", "pedestal_x", "pedestal_z"}
    set2 = block_containing(sets, "telescope_rz")
    assert {"pedestal_rx", "telescope_rx", "pedestal_y"} <= set(set2.states)
    yaw = block_containing(triangular_blocks(cl.A, cl.state_labels), "pedestal_rz")
    assert set(yaw.states) == {"pedestal_rz", "pedestal_rz_dot"}
