"""Fault injection with real processes: nothing is lost, nothing partial is served.

* ``arcsec run`` killed with SIGKILL at seeded random points while it writes
  (a wrapper slows each write so the points land inside the write phase);
  every file on disk is complete after each kill, and a rerun is byte-identical
  to an undisturbed run;
* two concurrent runs on one cache and one output folder;
* a damaged cache entry or sweep chunk is recomputed with one warning line;
* one worker of a 2-worker Dask cluster on 127.0.0.1 killed mid-sweep, and a
  cluster left without workers;
* the local pool's processes end with a parent killed by SIGKILL;
* an output folder that cannot be written: exit 2, one line, nothing changes.

Every process is bounded by a timeout; every file goes under ``tmp_path``.
The studies are the cheapest with a table and a figure (crew-spectrum) and a
two-payload payload-sensitivity sweep.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from arcsec.studies.framework import cache
from arcsec.studies.framework.sweep_exec import ChunkFailed, SweepStalled, make_chunks, run_chunks

ROOT = Path(__file__).resolve().parents[1]
STUDY = "crew-spectrum"
TIMEOUT_S = 240
#: Seconds each slowed write call sleeps in the kill test (widens the write phase).
WRITE_DELAY_S = 0.02

SLOW_WRITES = f"""
import os, pathlib, sys, time

def slowed(f):
    def call(*args, **kwargs):
        if not slowed.started:
            slowed.started = True
            sys.stderr.write("WRITING\\n")
            sys.stderr.flush()
        time.sleep({WRITE_DELAY_S})
        return f(*args, **kwargs)
    return call

slowed.started = False
os.replace, os.rename, os.fsync = slowed(os.replace), slowed(os.rename), slowed(os.fsync)
pathlib.Path.write_bytes = slowed(pathlib.Path.write_bytes)
from arcsec.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _env(cache_dir: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1",
            "ARCSEC_CACHE_DIR": str(cache_dir)}


def _arcsec(args, cache_dir: Path, cwd: Path, check_exit: int | None = 0):
    proc = subprocess.run([sys.executable, "-m", "arcsec", *args], cwd=cwd,
                          env=_env(cache_dir), capture_output=True, text=True,
                          timeout=TIMEOUT_S)
    if check_exit is not None:
        assert proc.returncode == check_exit, proc.stderr
    return proc


def _files(folder: Path) -> dict[str, bytes]:
    """Visible files under ``folder`` (relative path -> bytes)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and not any(part.startswith(".") for part in
                                       p.relative_to(folder).parts)}


def _hidden(folder: Path) -> list[str]:
    return sorted(str(p) for p in folder.rglob(".*"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An undisturbed ``arcsec run crew-spectrum``: its output files and cache folder."""
    root = tmp_path_factory.mktemp("reference")
    _arcsec(["run", STUDY, "--out", str(root / "out")], root / "cache", root)
    return {"files": _files(root / "out"), "cache": root / "cache"}


def _entries_intact(cache_dir: Path) -> None:
    """Every visible result entry in ``cache_dir`` decodes (digests and schema hold)."""
    results = cache_dir / "results"
    for entry in results.iterdir() if results.is_dir() else ():
        if not entry.name.startswith("."):
            cache.decode_entry(entry.name, entry)


# --- SIGKILL during the writes ----------------------------------------------------------------

def _await_first_write(proc: subprocess.Popen) -> None:
    """Read the slowed run's stderr (status lines) up to its first write."""
    seen = []
    for line in proc.stderr:
        if line == "WRITING\n":
            return
        seen.append(line)
    raise AssertionError("the run exited before writing:\n" + "".join(seen))


def _kill_during_writes(delay_s: float, out: Path, cache_dir: Path, cwd: Path) -> bool:
    """Start the slowed run, SIGKILL it ``delay_s`` after its first write; whether it was
    still running when killed."""
    script = cwd / "slow_writes.py"
    script.write_text(SLOW_WRITES)
    proc = subprocess.Popen([sys.executable, str(script), "run", STUDY, "--out", str(out)],
                            cwd=cwd, env=_env(cache_dir), stderr=subprocess.PIPE, text=True)
    try:
        _await_first_write(proc)
        time.sleep(delay_s)
        running = proc.poll() is None
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=TIMEOUT_S)
        return running
    finally:
        proc.kill()
        proc.stderr.close()


def _write_phase_s(tmp_path: Path, reference) -> float:
    """Seconds from the first write of the slowed run to its exit (undisturbed)."""
    script = tmp_path / "slow_writes.py"
    script.write_text(SLOW_WRITES)
    proc = subprocess.Popen([sys.executable, str(script), "run", STUDY, "--out",
                             str(tmp_path / "timed-out")], cwd=tmp_path,
                            env=_env(tmp_path / "timed-cache"), stderr=subprocess.PIPE,
                            text=True)
    _await_first_write(proc)
    start = time.perf_counter()
    assert proc.wait(timeout=TIMEOUT_S) == 0, proc.stderr.read()
    proc.stderr.close()
    assert _files(tmp_path / "timed-out") == reference["files"]  # the wrapper changes nothing
    return time.perf_counter() - start


def _rerun_in_process(out: Path, cache_dir: Path, monkeypatch) -> None:
    """``arcsec run STUDY`` in this process (no results kept from earlier runs)."""
    from arcsec.cli import main
    from arcsec.studies.framework import runner

    monkeypatch.setattr(runner, "_SESSION", {})
    monkeypatch.setenv("ARCSEC_CACHE_DIR", str(cache_dir))
    assert main(["run", STUDY, "--out", str(out)]) == 0


@pytest.mark.parametrize("kills", [pytest.param(4, id="4-kills"),
                                   pytest.param(16, id="16-kills", marks=pytest.mark.slow)])
def test_sigkill_during_writes_then_rerun_is_byte_identical(tmp_path, reference, monkeypatch,
                                                            capsys, kills):
    window_s = _write_phase_s(tmp_path, reference)
    rng = np.random.default_rng(20)
    delays = window_s * (np.arange(kills) + rng.uniform(size=kills)) / kills  # stratified
    interrupted = 0
    for i, delay in enumerate(delays):
        out, cache_dir = tmp_path / f"out-{i}", tmp_path / f"cache-{i}"
        interrupted += _kill_during_writes(float(delay), out, cache_dir, tmp_path)
        # nothing partial: each visible file is absent or the complete reference file
        for name, data in (_files(out) if out.exists() else {}).items():
            assert reference["files"][name] == data, name
        _entries_intact(cache_dir)
        _rerun_in_process(out, cache_dir, monkeypatch)
        assert _files(out) == reference["files"]
        assert _hidden(out) == [] and _hidden(cache_dir / "results") == []  # temporaries gone
        _entries_intact(cache_dir)
    assert "warning" not in capsys.readouterr().err
    assert interrupted >= kills // 2  # most kills hit a running process


def test_two_concurrent_runs_leave_intact_identical_files(tmp_path, reference):
    out, cache_dir = tmp_path / "out", tmp_path / "cache"
    procs = [subprocess.Popen([sys.executable, "-m", "arcsec", "run", STUDY, "--out", str(out)],
                              cwd=tmp_path, env=_env(cache_dir), stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    for p in procs:
        _, err = p.communicate(timeout=TIMEOUT_S)
        assert p.returncode == 0 and "warning" not in err, err
    assert _files(out) == reference["files"]
    assert _hidden(out) == [] and _hidden(cache_dir / "results") == []
    entries = [e for e in (cache_dir / "results").iterdir()]
    assert len(entries) == 1
    _entries_intact(cache_dir)


# --- damaged cache entries and sweep chunks ---------------------------------------------------

@pytest.mark.parametrize("damage", ["truncate", "garbage"])
def test_a_damaged_cache_entry_is_recomputed_with_one_warning(tmp_path, reference, damage):
    cache_dir = tmp_path / "cache"
    shutil.copytree(reference["cache"], cache_dir)
    (entry,) = (cache_dir / "results").iterdir()
    target = entry / ("table-0.nc" if damage == "truncate" else "entry.json")
    data = target.read_bytes()
    target.write_bytes(data[: len(data) // 2] if damage == "truncate"
                       else os.urandom(len(data)))
    proc = _arcsec(["run", STUDY, "--out", str(tmp_path / "out")], cache_dir, tmp_path)
    warnings = [line for line in proc.stderr.splitlines() if line.startswith("arcsec:")]
    assert len(warnings) == 1 and "discarding damaged cache entry" in warnings[0]
    assert "Traceback" not in proc.stderr
    assert _files(tmp_path / "out") == reference["files"]
    _entries_intact(cache_dir)


SWEEP = ["run", "payload-sensitivity", "--set", "n_per_option=2", "--set", "chunk_size=1",
         "--executor", "serial"]


def test_damaged_sweep_chunks_are_recomputed_with_one_warning_each(tmp_path):
    cache_dir, out = tmp_path / "cache", tmp_path / "out"
    _arcsec(SWEEP + ["--out", str(out)], cache_dir, tmp_path)
    before = _files(out)
    (store,) = (cache_dir / "sweeps").iterdir()
    results_nc = (store / "results.nc").read_bytes()
    chunks = sorted(store.glob("chunk-*.nc"))
    assert len(chunks) == 6
    chunks[1].write_bytes(chunks[1].read_bytes()[:40])  # truncated
    chunks[4].write_bytes(os.urandom(chunks[4].stat().st_size))  # garbage
    shutil.rmtree(cache_dir / "results")  # so the study reruns and resumes the sweep
    proc = _arcsec(SWEEP + ["--out", str(out)], cache_dir, tmp_path)
    warnings = [line for line in proc.stderr.splitlines() if line.startswith("arcsec:")]
    assert len(warnings) == 2 and all("discarding damaged sweep chunk" in w for w in warnings)
    assert _files(out) == before
    assert (store / "results.nc").read_bytes() == results_nc
    assert len(list(store.glob("chunk-*.nc"))) == 6


# --- Dask ------------------------------------------------------------------------------------

def slow_noise(chunk) -> xr.Dataset:
    """Random numbers from the chunk's seed, after 0.3 s of waiting (a stand-in for work)."""
    time.sleep(0.3)
    return xr.Dataset({"x": ("i", chunk.rng().standard_normal(4))},
                      coords={"chunk": chunk.index})


def _when_stored(store: Path, count: int, action, timeout_s: float = TIMEOUT_S):
    """A thread that runs ``action`` once ``count`` chunk files are in ``store``."""
    def watch():
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if len(list(store.glob("chunk-*.nc"))) >= count:
                action()
                return
            time.sleep(0.05)

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def test_killing_a_dask_worker_mid_sweep_loses_nothing(tmp_path):
    distributed = pytest.importorskip("distributed")
    from arcsec.studies.ips import payload_sensitivity as ps
    from arcsec.studies.ips.payload_metrics import evaluate_chunk

    chunks = ps.sweep_chunks(ps.Config(n_per_option=4, chunk_size=1))
    local = run_chunks(evaluate_chunk, chunks, executor="local", workers=2,
                       store_dir=tmp_path / "local", progress=False)
    store = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        pids = client.run(os.getpid)
        victim = pids[sorted(pids)[0]]
        killed = _when_stored(store, 2, lambda: os.kill(victim, signal.SIGKILL))
        try:
            paths = run_chunks(evaluate_chunk, chunks, executor="dask", scheduler=cluster,
                               store_dir=store, progress=False, worker_timeout_s=60)
        except (ChunkFailed, SweepStalled) as exc:  # a clear failure, then a resume
            assert "\n" not in str(exc)
            paths = run_chunks(evaluate_chunk, chunks, executor="dask", scheduler=cluster,
                               store_dir=store, progress=False, worker_timeout_s=60)
        killed.join(timeout=1)
        assert not killed.is_alive()
        with pytest.raises(ProcessLookupError):
            os.kill(victim, 0)
    assert [p.read_bytes() for p in paths] == [p.read_bytes() for p in local]
    assert ps.assemble(paths).identical(ps.assemble(local))


def test_a_dask_sweep_without_workers_stops_with_one_line_and_resumes(tmp_path):
    distributed = pytest.importorskip("distributed")
    chunks = make_chunks([None] * 8, seed=3)
    store = tmp_path / "store"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:  # in-process comms
        retire = _when_stored(store, 2, lambda: cluster.scale(0))
        start = time.monotonic()
        with pytest.raises(SweepStalled) as info:
            run_chunks(slow_noise, chunks, executor="dask", scheduler=cluster,
                       store_dir=store, progress=False, worker_timeout_s=2.0)
        assert time.monotonic() - start < 60
        retire.join(timeout=1)
        message = str(info.value)
        assert "\n" not in message and "no Dask worker" in message and "2 s" in message
        assert "rerun to resume" in message
        stored = len(list(store.glob("chunk-*.nc")))
        assert 2 <= stored < 8
        cluster.scale(1)
        paths = run_chunks(slow_noise, chunks, executor="dask", scheduler=cluster,
                           store_dir=store, progress=False, worker_timeout_s=30.0)
    serial = run_chunks(slow_noise, chunks, executor="serial", store_dir=tmp_path / "serial",
                        progress=False)
    assert [p.read_bytes() for p in paths] == [p.read_bytes() for p in serial]


def quick_noise(chunk) -> xr.Dataset:
    """Random numbers from the chunk's seed."""
    return xr.Dataset({"x": ("i", chunk.rng().standard_normal(4))},
                      coords={"chunk": chunk.index})


def test_pool_workers_send_encoded_chunks_and_this_process_only_writes(tmp_path, monkeypatch):
    """The netCDF encoding runs where a chunk was computed: with ``encode`` broken in this
    process only, a pool sweep still stores every chunk, bit-identical to a serial one."""
    import arcsec.studies.framework.sweep_exec as sweep_exec

    chunks = make_chunks([None] * 6)
    serial = run_chunks(quick_noise, chunks, executor="serial", store_dir=tmp_path / "serial",
                        progress=False)
    monkeypatch.setattr(sweep_exec, "encode", lambda dataset: pytest.fail("encoded here"))
    pool = run_chunks(quick_noise, chunks, executor="local", workers=2,
                      store_dir=tmp_path / "pool", progress=False)
    assert [p.read_bytes() for p in pool] == [p.read_bytes() for p in serial]


# --- the local pool ends with its parent -------------------------------------------------------

POOL_SWEEP = """
import sys, time
import xarray as xr
from arcsec.studies.framework.sweep_exec import make_chunks, run_chunks

def slow(chunk):
    time.sleep(0.5)
    return xr.Dataset({"x": ("i", chunk.rng().standard_normal(3))})

if __name__ == "__main__":
    run_chunks(slow, make_chunks([None] * 40), executor="local", workers=2,
               store_dir=sys.argv[1], progress=False)
"""


def test_sigkill_of_the_parent_leaves_no_pool_process(tmp_path):
    psutil = pytest.importorskip("psutil")
    script = tmp_path / "pool_sweep.py"
    script.write_text(POOL_SWEEP)
    store = tmp_path / "store"
    proc = subprocess.Popen([sys.executable, str(script), str(store)], cwd=tmp_path,
                            env=_env(tmp_path / "cache"))
    try:
        deadline = time.monotonic() + TIMEOUT_S
        while len(list(store.glob("chunk-*.nc"))) < 2 and time.monotonic() < deadline:
            assert proc.poll() is None
            time.sleep(0.05)
        children = psutil.Process(proc.pid).children(recursive=True)
        assert len(children) >= 3  # fork server, resource tracker, two workers
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        _, alive = psutil.wait_procs(children, timeout=15)
        assert alive == []
    finally:
        proc.kill()


# --- an output folder that cannot be written ----------------------------------------------------

def _snapshot(folder: Path) -> dict[str, tuple]:
    return {str(p): (p.is_dir(), p.stat().st_mode, None if p.is_dir() else p.read_bytes())
            for p in sorted(folder.rglob("*"))}


@pytest.mark.parametrize("where", ["a file", "under a file", "under /proc", "read-only folder"])
def test_an_unwritable_output_folder_exits_2_and_changes_nothing(tmp_path, monkeypatch, capsys,
                                                                 where):
    from arcsec.cli import main

    if where == "read-only folder" and os.geteuid() == 0:
        pytest.skip("root can write into a read-only folder")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ARCSEC_CACHE_DIR", str(tmp_path / "cache"))
    blocker = tmp_path / "blocker"
    blocker.write_text("a file")
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    out = {"a file": blocker, "under a file": blocker / "out", "under /proc": "/proc/arcsec-out",
           "read-only folder": locked}[where]
    before = _snapshot(tmp_path)
    assert main(["run", STUDY, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    (line,) = captured.err.splitlines()
    assert line.startswith("arcsec: error: --out")
    assert _snapshot(tmp_path) == before  # not even a cache entry


def test_an_empty_cache_variable_exits_2_and_writes_nothing(tmp_path, monkeypatch, capsys):
    from arcsec.cli import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ARCSEC_CACHE_DIR", "")
    assert main(["run", STUDY, "--out", str(tmp_path / "out")]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("arcsec: error: ARCSEC_CACHE_DIR: is empty")
    assert not (tmp_path / "out" / STUDY).exists()
    assert [p.name for p in tmp_path.iterdir()] in ([], ["out"])


def test_cache_info_reports_json(tmp_path, reference):
    proc = _arcsec(["cache", "info", "--json"], reference["cache"], tmp_path)
    info = json.loads(proc.stdout)
    assert info["results"] == 1 and info["folder"] == str(reference["cache"])
