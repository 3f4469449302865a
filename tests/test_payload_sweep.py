"""Payload-sensitivity sweeps: executors agree bit for bit, resume, retry; the study runs.

A Dask ``LocalCluster`` with two in-process workers is started here; the local
pool uses two worker processes. Sweeps are a few designs each.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from threadpoolctl import threadpool_limits

from arcsec.design.disk_margin import worst_channel_disk_margin
from arcsec.design.loops import close_loop, free_eigenvalue_count, loop_transfer
from arcsec.design.lti import flexible_eigenvalues
from arcsec.design.margins import loop_margins
from arcsec.plants.ips.payload_family import OPTIONS, Payload, gimbal_overrides, pallet_overrides
from arcsec.plants.registry import get_entry, plant_params
from arcsec.studies.framework.base import STATUSES
from arcsec.studies.framework.sweep_exec import ChunkFailed, load_chunk, make_chunks, run_chunks
from arcsec.studies.ips import payload_sensitivity as ps
from arcsec.studies.ips.payload_metrics import OptionModel, evaluate, evaluate_chunk

SMALL = ps.Config(n_per_option=4, chunk_size=2)


@pytest.fixture(autouse=True)
def single_threaded_blas():
    """Direct evaluations run as in the sweep workers (and much faster on 2 cores)."""
    with threadpool_limits(limits=1):
        yield


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as c:
        yield c


# --- chunk functions for the executor tests (module level: the workers import them) ---

def noise(chunk) -> xr.Dataset:
    """Random numbers from the chunk's own seed."""
    return xr.Dataset({"x": ("i", chunk.rng().standard_normal(5))},
                      coords={"chunk": chunk.index})


def _marker(chunk, name: str) -> Path:
    return Path(chunk.work) / f"{name}-{chunk.index}"


def logged(chunk) -> xr.Dataset:
    """``noise``, leaving one file per evaluation; raises while a ``fail-i`` file exists."""
    (Path(chunk.work) / f"ran-{chunk.index}-{uuid.uuid4().hex}").touch()
    if _marker(chunk, "fail").exists():
        raise RuntimeError(f"chunk {chunk.index} told to fail")
    return noise(chunk)


def raises_once(chunk) -> xr.Dataset:
    """Raises on the first evaluation of chunk 1, then behaves."""
    if chunk.index == 1 and not _marker(chunk, "raised").exists():
        _marker(chunk, "raised").touch()
        raise RuntimeError("transient failure")
    return noise(chunk)


def crashes_once(chunk) -> xr.Dataset:
    """Kills its worker process on the first evaluation of chunk 1."""
    if chunk.index == 1 and not _marker(chunk, "crashed").exists():
        _marker(chunk, "crashed").touch()
        os._exit(1)
    return noise(chunk)


def _noise_chunks(tmp_path, n=4):
    return make_chunks([str(tmp_path)] * n, seed=7)


def _contents(paths) -> list[bytes]:
    return [Path(p).read_bytes() for p in paths]


# --- executors --------------------------------------------------------------------------

def test_study_chunks_agree_bit_for_bit_across_executors(tmp_path, cluster):
    chunks = ps.sweep_chunks(SMALL)
    runs = {name: run_chunks(evaluate_chunk, chunks, store_dir=tmp_path / name, progress=False,
                             **kw)
            for name, kw in {"serial": {"executor": "serial"},
                             "local": {"executor": "local", "workers": 2},
                             "dask": {"executor": "dask", "scheduler": cluster}}.items()}
    reference = _contents(runs["serial"])
    assert _contents(runs["local"]) == reference
    assert _contents(runs["dask"]) == reference
    ds = ps.assemble(runs["dask"])
    assert dict(ds.sizes) == {"option": 3, "payload": 4, "axis": 3}
    assert list(ds.option.values) == list(OPTIONS)


def test_seeded_chunks_independent_of_worker_count(tmp_path):
    chunks = _noise_chunks(tmp_path, 6)
    one = run_chunks(noise, chunks, executor="local", workers=1, store_dir=tmp_path / "one",
                     progress=False)
    two = run_chunks(noise, chunks, executor="local", workers=2, store_dir=tmp_path / "two",
                     progress=False)
    assert _contents(one) == _contents(two)
    assert len({load_chunk(p).x.values[0] for p in one}) == 6  # every chunk its own seed


def test_resume_after_interruption(tmp_path):
    chunks = _noise_chunks(tmp_path, 5)
    _marker(chunks[3], "fail").touch()
    with pytest.raises(ChunkFailed, match="chunk 3"):
        run_chunks(logged, chunks, executor="serial", store_dir=tmp_path / "s", retries=0,
                   progress=False)
    assert sorted(p.name for p in (tmp_path / "s").glob("chunk-*.nc")) == [
        f"chunk-{i:06d}.nc" for i in range(3)]
    _marker(chunks[3], "fail").unlink()
    for f in tmp_path.glob("ran-*"):
        f.unlink()
    paths = run_chunks(logged, chunks, executor="serial", store_dir=tmp_path / "s",
                       progress=False)
    assert sorted(int(f.name.split("-")[1]) for f in tmp_path.glob("ran-*")) == [3, 4]
    fresh = run_chunks(noise, chunks, executor="serial", store_dir=tmp_path / "fresh",
                       progress=False)
    assert _contents(paths) == _contents(fresh)


def test_a_crashed_worker_chunk_is_retried(tmp_path):
    chunks = _noise_chunks(tmp_path)
    paths = run_chunks(crashes_once, chunks, executor="local", workers=2,
                       store_dir=tmp_path / "pool", progress=False)
    assert _marker(chunks[1], "crashed").exists()
    expected = run_chunks(noise, chunks, executor="serial", store_dir=tmp_path / "ref",
                          progress=False)
    assert _contents(paths) == _contents(expected)


@pytest.mark.parametrize("executor", ["serial", "dask"])
def test_a_raising_chunk_is_retried(tmp_path, cluster, executor):
    chunks = _noise_chunks(tmp_path)
    paths = run_chunks(raises_once, chunks, executor=executor, scheduler=cluster,
                       store_dir=tmp_path / "s", progress=False)
    assert _marker(chunks[1], "raised").exists()
    assert len(paths) == 4 and all(p.exists() for p in paths)


def test_retries_are_bounded_and_other_chunks_kept(tmp_path):
    chunks = _noise_chunks(tmp_path)
    _marker(chunks[0], "fail").touch()
    with pytest.raises(ChunkFailed) as info:
        run_chunks(logged, chunks, executor="serial", store_dir=tmp_path / "s", retries=2,
                   progress=False)
    assert info.value.index == 0 and info.value.attempts == 3
    assert len(list(tmp_path.glob("ran-0-*"))) == 3
    assert not (tmp_path / "s" / "chunk-000000.nc").exists()


def test_a_store_of_another_sweep_is_refused(tmp_path):
    run_chunks(noise, _noise_chunks(tmp_path, 2), executor="serial", store_dir=tmp_path / "s",
               progress=False)
    with pytest.raises(ValueError, match="another sweep"):
        run_chunks(noise, _noise_chunks(tmp_path, 3), executor="serial",
                   store_dir=tmp_path / "s", progress=False)


# --- payload family and metrics ---------------------------------------------------------

def _seed_telescope(offset_m: float, f_hz: float) -> Payload:
    """The Table 2-1 telescope (m6, J6) as a payload."""
    p = plant_params("iog")
    m, J = p["mass.m6"], p["inertia.J6"]
    extents = np.sqrt((J.sum() / 2 - J) / m)
    return Payload(m, tuple(extents), offset_m, f_hz, 0.0)


def test_latin_hypercube_is_seeded_and_stratified():
    fam = ps.family(ps.Config())
    u = fam.unit_sample(16, seed=3)
    assert np.array_equal(u, fam.unit_sample(16, seed=3))
    assert all(sorted(np.floor(u[:, j] * 16).astype(int)) == list(range(16))
               for j in range(u.shape[1]))
    values = fam.physical("sepb", u)
    assert values[:, 4].min() >= 0.005 and values[:, 4].max() <= 0.1


def test_every_sampled_payload_is_a_valid_plant():
    fam = ps.family(ps.Config())
    for option in OPTIONS:
        model = OptionModel.load(option, 1.0, (0.2, 100.0))
        for row in fam.physical(option, fam.unit_sample(40, seed=1)):
            model.base.with_overrides(model.overrides(Payload.from_row(row)))  # validates


def test_seed_telescope_reproduces_the_iog_calibration_point():
    base = plant_params("iog")
    ov = gimbal_overrides(_seed_telescope(1.85, 20.0), base)
    p = base.with_overrides(ov)
    for key in ("mass.m6", "inertia.J6", "geometry.r4", "interface_56.k_per_hz2",
                "interface_56.d_per_hz"):
        np.testing.assert_allclose(p[key], base[key], rtol=2e-3, err_msg=key)
    metrics = evaluate(OptionModel.load("iog", 2.0, (0.2, 100.0)),
                       _seed_telescope(1.85, 20.0))
    assert metrics["stable"]
    assert metrics["peak_arcsec"] == pytest.approx(1.0, rel=2e-3)  # H1, the calibration point


def test_fp_composite_with_the_seed_telescope_is_table_2_3():
    base = plant_params("fp")
    ref = plant_params("iog")
    p = base.with_overrides(pallet_overrides(_seed_telescope(0.0, 10.0), base,
                                             ref["mass.m6"], ref["inertia.J6"]))
    for key in ("mass.m3", "inertia.J3", "geometry.R230", "geometry.RE30",
                "interface_23.K_per_hz2", "interface_23.D_per_hz", "interface_23.k_per_hz2",
                "interface_23.d_per_hz", "interface_23.f_rotational"):
        np.testing.assert_allclose(p[key], base[key], rtol=1e-3, atol=1e-12, err_msg=key)


def test_fast_disk_margin_matches_loop_margins():
    p = plant_params("fp")
    model = OptionModel.load("fp", 1.0, (0.2, 100.0))
    plant = get_entry("fp").builder(p).to_statespace()
    loop = model.loop(p)
    closed = close_loop(plant, loop)
    n_free = free_eigenvalue_count(plant, loop)
    poles = flexible_eigenvalues(np.linalg.eigvals(closed.A), n_free, closed.A)
    reference = min(loop_margins(loop_transfer(plant, loop, "actuator", i), n_rigid=n_free)
                    .disk.alpha for i in range(3))
    assert worst_channel_disk_margin(plant, loop, poles) == pytest.approx(reference, rel=1e-9)


# --- the study --------------------------------------------------------------------------

def test_small_study_run(tmp_path):
    config = ps.Config(n_per_option=6, chunk_size=3, executor="serial",
                       store_dir=str(tmp_path / "store"))
    result = ps.run(config)
    assert {"summary", "worst", "drivers"} <= set(result.tables)
    assert all("(" in caption for caption, _ in result.tables.values())  # units stated
    summary = result.tables["summary"][1]
    assert list(summary.option) == ["IOG", "SEPB", "FP"]
    assert summary.payloads.tolist() == [6, 6, 6]
    assert {"error_maps", "error_distribution"} <= set(result.figures)
    assert len(result.comparisons) == 3 and all(c.status in STATUSES
                                                for c in result.comparisons)
    ds = xr.load_dataset(tmp_path / "store" / "results.nc", engine="scipy")
    assert dict(ds.sizes) == {"option": 3, "payload": 6, "axis": 3}
    assert ds.peak_arcsec.attrs["units"] == "arcsec"
    assert bool((ds.stable | np.isinf(ds.peak_arcsec)).all())  # unstable -> inf error
    # the eigenvalues at the sampled stiffness agree with the neutral-stiffness scan: every
    # payload stiffer than its neutral frequency is stable (softer ones may sit in a stable
    # gap between two unstable bands)
    above_neutral = ~(ds.interface_hz < ds.neutral_hz)
    assert bool((ds.stable | ~above_neutral).all())
    again = ps.run(config)  # resumes from the stored chunks
    assert again.tables["summary"][1].equals(summary)
