"""Payload-sensitivity sweeps: cost of one design, of its neutral stiffness, and against size.

Design cost: the study's own chunks (48 designs, 16 per IPS option, 2 per
chunk) in one process after a warm-up sweep, storage included. Their
throughput on 2 pool workers and a 2-worker Dask cluster is
``bench_parallel``'s.

Model size: one design (closed loop, eigenvalues, disk margin, 30 s crew
response, neutral stiffness; :func:`studies.payload_metrics.design_metrics`)
on a free-floating chain of N flexible bodies (3 rotational degrees of freedom
each, translation rigid at every joint), a 1 Hz CMG loop on the base and the
line of sight on the tip body, from about 70 to 420 closed-loop states. The
fitted exponent of cost against states is printed beside the O(n^3) of dense
eigenvalue problems, and each cost as a multiple of one
``numpy.linalg.eigvals`` of that closed loop, the floor.
"""

from __future__ import annotations

import math
import tempfile

import numpy as np
from timing import best_of, ratio_to_floor

from arcsec.design.loops import CMG, Gyro, LoopChannel, PointingLoop, close_loop
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.ips.loops import calibrated
from arcsec.plants.multibody import Assembly
from arcsec.plants.registry import get_entry
from arcsec.studies.framework.sweep_exec import run_chunks
from arcsec.studies.ips import payload_sensitivity as ps
from arcsec.studies.ips.payload_metrics import OptionModel, design_metrics, evaluate_chunk

THROUGHPUT = ps.Config(n_per_option=16, chunk_size=2)
CHAIN_LINKS = (8, 16, 32, 48, 66)
LINK_INERTIA = np.array([20.0, 24.0, 28.0])  # kg*m^2
LINK_MASS = 20.0  # kg
LINK_SPACING = 0.1  # m


def _design_cost_row() -> dict:
    """One design's cost in one process: the study's chunks, stored as a sweep stores them."""
    chunks = ps.sweep_chunks(THROUGHPUT)
    n = THROUGHPUT.n_per_option * 3

    def sweep() -> None:
        with tempfile.TemporaryDirectory() as store:
            run_chunks(evaluate_chunk, chunks, store_dir=store, progress=False,
                       executor="serial")

    sweep()  # first-call costs (imports, caches)
    iog = OptionModel.load("iog", THROUGHPUT.iog_bandwidth_hz, (0.2, 100.0))
    p = iog.base
    A = close_loop(get_entry("iog").builder(p).to_statespace(), iog.loop(p)).A
    t_serial, t_eig, _ = ratio_to_floor(sweep, lambda: np.linalg.eigvals(A), repeats=2)
    return {"benchmark": "payload design cost", "case": "one IPS design, one process",
            "arcsec_s": t_serial / n, "baseline": "-", "baseline_s": float("nan"),
            "accuracy": f"{t_serial / n / t_eig:.0f}x one eigvals ({t_eig * 1e3:.2f} ms)",
            "note": f"mean over {n} designs of the 3 options, chunk storage included; floor: "
                    f"eigvals of the {A.shape[0]}-state IOG closed loop; per design: closed "
                    "loop, eigenvalues, 3-channel disk margin, 30 s crew response and the "
                    "neutral stiffness",
            "eig_ratio": t_serial / n / t_eig, "eig_s": t_eig, "target": 20}


def chain(n_links: int):
    """Free-floating base plus ``n_links`` bodies joined by rotational springs.

    Joint i carries the links above it; its stiffness puts that stack at a
    cantilever frequency between 5 Hz (at the base) and 40 Hz (at the tip).
    Returns the model, the tip joint's name and its frequency (Hz).
    """
    asm = Assembly(f"chain-{n_links}")
    asm.add_body("base", 1e4, [1e5, 1.2e5, 1.4e5], (0.0, 0.0, 0.0))
    asm.add_force_input("crew", "base", (-5.0, 0.0, 0.0))
    previous = "base"
    freqs = np.geomspace(5.0, 40.0, n_links)
    for i, f in enumerate(freqs, start=1):
        name = f"link{i}"
        asm.add_body(name, LINK_MASS, LINK_INERTIA, (0.0, 0.0, i * LINK_SPACING))
        carried = (n_links - i + 1) * LINK_INERTIA
        w = 2 * np.pi * f
        asm.add_compliant_interface(f"joint{i}", previous, name,
                                    (0.0, 0.0, (i - 0.5) * LINK_SPACING),
                                    k=carried * w**2, d=2 * 0.01 * carried * w)
        previous = name
    asm.add_torque_input("cmg", "base")
    asm.fix_center_of_mass(prefer="base")
    asm.add_angle_outputs("base", "base")
    asm.add_angle_outputs("los", previous, axes="xy", rates=False)
    return asm.assemble(), f"joint{n_links}", float(freqs[-1])


def _chain_loop(model, sa) -> PointingLoop:
    """CMG loop on the base, 1 Hz, gains on the chain's rigid-body inertia about each axis."""
    rigid = [np.array([c.endswith(f"_r{a}") for c in model.coords], dtype=float) for a in "xyz"]
    J = [u @ model.M @ u for u in rigid]
    return PointingLoop(tuple(
        LoopChannel(f"base_omega_{a}", f"cmg_T{a}", table_gains(J_a, 1.0),
                    Gyro(sa.gyro_hz, sa.gyro_damping), CMG(sa.cmg_hz, sa.cmg_damping))
        for a, J_a in zip("xyz", J, strict=True)))


def _scaling_rows() -> list[dict]:
    sa = calibrated()
    profile = sa.profile((0.0, 1.0, 0.0))
    states, costs, floors = [], [], []
    for n_links in CHAIN_LINKS:
        model, joint, f_hz = chain(n_links)
        loop = _chain_loop(model, sa)
        A = close_loop(model.to_statespace(), loop).A
        t_design, t_eig, _ = ratio_to_floor(
            lambda m=model, lp=loop, j=joint, f=f_hz: design_metrics(m, lp, profile, j, f,
                                                                     (0.2, 100.0)),
            lambda a=A: np.linalg.eigvals(a), repeats=1 if n_links > 32 else 2)
        states.append(A.shape[0])
        costs.append(t_design)
        floors.append(t_eig)
    exponent = np.polyfit(np.log(states), np.log(costs), 1)[0]
    eig_exponent = np.polyfit(np.log(states), np.log(floors), 1)[0]
    rows = [{"benchmark": "payload design cost", "case": f"chain, {n} closed-loop states",
             "arcsec_s": c, "baseline": f"n^3 from {states[0]} states",
             "baseline_s": costs[0] * (n / states[0]) ** 3,
             "accuracy": f"{c / e:.0f}x one eigvals ({e * 1e3:.1f} ms)", "note": ""}
            for n, c, e in zip(states, costs, floors, strict=True)]
    rows[-1]["note"] = (f"fitted cost ~ n^{exponent:.2f} over {states[0]}-{states[-1]} "
                        f"states, O(n^3) expected (eigvals alone: n^{eig_exponent:.2f})")
    return rows


def _neutral_rows() -> list[dict]:
    """Neutral stiffness of each option's nominal design: direct solve vs the former scan.

    Ours: :func:`design.stiffness.neutral_stiffness` with ``complete=False`` as
    the sweep calls it (batched grid walked down from the top, the dips between
    grid points probed for narrower islands of instability, Newton on the
    critical eigenvalue). Baseline: the former method, a full scan of the
    spectral abscissa on the same grid with every sign change refined by
    Brent's method (:func:`design.locus.imaginary_axis_crossings`, rtol 1e-9),
    which does not probe.
    The accuracy is each against a fine bisection (1e-14) of the topmost sign
    change of a 400-point scan.
    """
    from arcsec.design.locus import imaginary_axis_crossings
    from arcsec.design.loops import free_eigenvalue_count
    from arcsec.design.lti import spectral_abscissa
    from arcsec.design.stiffness import loop_family, neutral_stiffness
    from arcsec.studies.ips.payload_metrics import CARRIER, NEUTRAL_GRID

    rows = []
    lo, hi = 1e-4, 1e2
    for option in ("iog", "sepb", "fp"):
        om = OptionModel.load(option, getattr(ps.Config(), f"{option}_bandwidth_hz"),
                              tuple(ps.Config().neutral_search_hz))
        p = om.base
        model, loop = get_entry(option).builder(p), om.loop(p)
        plant = model.to_statespace()
        n_free = free_eigenvalue_count(plant, loop)
        family = loop_family(model, CARRIER[option], loop, n_free)
        A = family.matrix(1.0)
        t_ours, t_eig, ours = ratio_to_floor(
            lambda f=family: neutral_stiffness(f, lo, hi, n_grid=NEUTRAL_GRID, complete=False),
            lambda a=A: np.linalg.eigvals(a))
        t_old, old = best_of(lambda f=family: imaginary_axis_crossings(
            f.matrix, lo, hi, n_rigid=f.n_rigid, n_grid=NEUTRAL_GRID))

        def abscissa(x, f=family):
            return spectral_abscissa(f.matrix(x), f.n_rigid)

        grid = np.geomspace(lo, hi, 400)
        unstable = np.flatnonzero([abscissa(x) >= 0 for x in grid])
        if unstable.size and unstable[-1] + 1 < grid.size:
            a, b = grid[unstable[-1]], grid[unstable[-1] + 1]
            while b - a > 1e-14 * b:
                mid = math.sqrt(a * b)
                a, b = (mid, b) if abscissa(mid) >= 0 else (a, mid)
            ref = b
        else:
            ref = math.inf if unstable.size else lo
        old_factor = old[-1].parameter if old else lo

        def err(x, ref=ref):
            return "0" if x == ref else f"{abs(x - ref) / ref:.0e}"

        rows.append({"benchmark": "neutral stiffness", "case": f"{option} nominal, p 1e-4..1e2",
                     "arcsec_s": t_ours, "baseline": "full scan + Brent (former)",
                     "baseline_s": t_old,
                     "accuracy": f"vs fine bisection: arcsec {err(ours.factor)} | former "
                                 f"{err(old_factor)}",
                     "note": f"{ours.evaluations} eigenvalue problems; {A.shape[0]}-state loop",
                     "eig_ratio": t_ours / t_eig, "eig_s": t_eig})
    return rows


def cases() -> list[dict]:
    return _neutral_rows() + [_design_cost_row()] + _scaling_rows()

