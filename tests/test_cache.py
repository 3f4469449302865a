"""The result cache holds data, not code: exact round trips, damaged entries recomputed,
keys that cover every input, a cache folder that cannot be written is skipped.

Studies used: plant-checks (tables only) and crew-spectrum (a table and a figure),
the cheapest ones.
"""

from __future__ import annotations

import importlib.metadata
import json
import pickle
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from arcsec.plants.params import ParamError
from arcsec.plants.registry import PARAMS_DIR, replacing_params
from arcsec.studies.framework import cache, runner
from arcsec.studies.framework.figures import figure_svg
from arcsec.studies.framework.table_codec import UnsupportedTable, decode_table, encode_table
from arcsec.studies.ips import payload_sensitivity


@pytest.fixture
def cache_here(tmp_path, monkeypatch, fresh_runs):
    """A fresh cache folder under ``tmp_path``, and no results kept from earlier runs."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("ARCSEC_CACHE_DIR", str(folder))
    return folder


def _outputs(outcome) -> dict[str, bytes]:
    """Every file ``write_outcome`` would write for ``outcome``, by name."""
    r = outcome.result
    files = {"result.json": runner.outcome_json(outcome).encode()}
    files |= {f"{k}.csv": f.to_csv(index=False).encode() for k, (_, f) in r.tables.items()}
    files |= {f"{k}.svg": figure_svg(fig).encode() for k, fig in r.figures.items()}
    return files


# --- table codec --------------------------------------------------------------------------

def test_every_column_kind_round_trips_exactly():
    frame = pd.DataFrame({
        "f64": [1.0, np.nan, -np.inf, 1e-300],
        "f32": np.array([1.5, 2.5, np.nan, 0.1], dtype=np.float32),
        "i64": np.array([2**62, -3, 0, 7], dtype=np.int64),
        "i32": np.array([1, 2, 3, 4], dtype=np.int32),
        "flag": [True, False, True, False],
        "text": ["a", "é ü", "", "x,y\n\"q\""],
        "mixed": [None, 1.25, "three", 4],
        3: [0.1, 0.2, 0.3, 0.4],  # a non-string column name
    })
    frame["maybe_text"] = pd.Series(["a", None, "c", "d"], dtype="str")
    back = decode_table(encode_table(frame))
    assert list(back.columns) == list(frame.columns)
    assert [str(t) for t in back.dtypes] == [str(t) for t in frame.dtypes]
    assert back.to_csv(index=False) == frame.to_csv(index=False)
    for column in frame.columns:
        a, b = frame[column].tolist(), back[column].tolist()
        assert [type(x) for x in a] == [type(x) for x in b], column
        assert [repr(x) for x in a] == [repr(x) for x in b], column


@pytest.mark.parametrize("index", [
    pd.Index(["a", "b", "c"], name="row"),
    pd.MultiIndex.from_tuples([("x", 1), ("x", 2), ("y", 1)], names=["option", "case"]),
    pd.RangeIndex(5, 8),
    pd.Index([0.5, 1.0, 2.0]),
])
def test_a_table_index_round_trips(index):
    frame = pd.DataFrame({"v": [1.0, 2.0, 3.0], "w": ["p", "q", "r"]}, index=index)
    back = decode_table(encode_table(frame))
    assert back.index.equals(frame.index) and list(back.index.names) == list(frame.index.names)
    assert back.equals(frame)


def test_an_empty_table_round_trips():
    frame = pd.DataFrame({"a": pd.Series([], dtype=float), "b": pd.Series([], dtype="str")})
    back = decode_table(encode_table(frame))
    assert list(back.columns) == ["a", "b"] and len(back) == 0
    assert [str(t) for t in back.dtypes] == [str(t) for t in frame.dtypes]


def test_a_table_the_codec_cannot_store_exactly_is_refused():
    with pytest.raises(UnsupportedTable):
        encode_table(pd.DataFrame({"when": pd.to_datetime(["2024-01-01"])}))
    with pytest.raises(UnsupportedTable):
        encode_table(pd.DataFrame({"cell": [[1, 2]]}))


# --- entries -------------------------------------------------------------------------------

@pytest.mark.parametrize("study", ["plant-checks", "crew-spectrum"])
def test_a_cached_result_writes_byte_identical_files(cache_here, study):
    fresh = runner.run_named(study, use_cache=True)
    assert fresh.error is None
    runner._SESSION.clear()
    key = cache.cache_key(study, fresh.result.config)
    hit = cache.load(key)
    assert hit is not None
    assert _outputs(runner.StudyOutcome(study, hit)) == _outputs(fresh)
    files = sorted(p.name for p in (cache_here / "results" / key).iterdir())
    assert all(Path(f).suffix in (".json", ".nc", ".svg", ".png") for f in files), files


def test_the_report_page_of_a_cached_result_is_that_of_the_fresh_one(cache_here):
    from arcsec.reports.render import render_html

    fresh = runner.run_named("crew-spectrum", use_cache=True)
    hit = cache.load(cache.cache_key("crew-spectrum", fresh.result.config))
    assert isinstance(next(iter(hit.figures.values())), str)  # the SVG text, no figure
    for raster in (False, True):  # the HTML report (SVG) and the PDF's page (PNG)
        assert (render_html([runner.StudyOutcome("crew-spectrum", hit)], raster)
                == render_html([fresh], raster))
    assert "data:image/png;base64," in render_html([fresh], raster=True)


def test_an_entry_keeps_the_order_of_the_settings_and_parameter_files(tmp_path):
    from arcsec.studies.framework.base import StudyResult

    result = StudyResult("toy", "Toy", (), {"zeta": 1, "alpha": 2.5, "mid": "x"},
                         param_files={"two-body": {"path": "b", "sha256": "0"},
                                      "iog": {"path": "a", "sha256": "1"}})
    for name, data in cache.encode_entry("k", result).items():
        (tmp_path / name).write_bytes(data)
    back = cache.decode_entry("k", tmp_path)
    assert list(back.config) == ["zeta", "alpha", "mid"] and back.config == result.config
    assert list(back.param_files) == ["two-body", "iog"]


def test_a_pickle_in_the_cache_folder_is_never_loaded(cache_here, tmp_path):
    marker = tmp_path / "code-ran"

    class Exploit:
        def __reduce__(self):
            return (Path.touch, (marker,))

    key = cache.cache_key("plant-checks", {})
    (cache_here / "results").mkdir(parents=True)
    (cache_here / f"{key}.pkl").write_bytes(pickle.dumps(Exploit()))
    (cache_here / "results" / f"{key}.pkl").write_bytes(pickle.dumps(Exploit()))
    outcome = runner.run_named("plant-checks", use_cache=True)
    assert outcome.error is None and not marker.exists()


def _stored_entry(study: str) -> Path:
    outcome = runner.run_named(study, use_cache=True)
    runner._SESSION.clear()
    return cache.results_dir() / cache.cache_key(study, outcome.result.config)


def _rewrite_json(entry: Path, edit) -> None:
    doc = json.loads((entry / "entry.json").read_text())
    edit(doc)
    (entry / "entry.json").write_text(json.dumps(doc))


DAMAGE = {
    "entry truncated": lambda e: (e / "entry.json").write_bytes(
        (e / "entry.json").read_bytes()[:100]),
    "entry garbage": lambda e: (e / "entry.json").write_bytes(b"\x00\xff" * 64),
    "entry empty": lambda e: (e / "entry.json").write_bytes(b""),
    "table truncated": lambda e: (e / "table-0.nc").write_bytes(
        (e / "table-0.nc").read_bytes()[:50]),
    "table garbage": lambda e: (e / "table-0.nc").write_bytes(b"CDF\x01" + b"\x07" * 300),
    "table missing": lambda e: (e / "table-0.nc").unlink(),
    "figure edited": lambda e: (e / "figure-0.svg").write_text("<svg/>"),
    "number edited": lambda e: _rewrite_json(
        e, lambda d: d["body"]["comparisons"][0].update(ours=1.0)),
    "old schema": lambda e: _rewrite_json(e, lambda d: d["body"].update(schema=0)),
    "not an object": lambda e: (e / "entry.json").write_text("[1, 2]"),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_entry_is_discarded_with_one_warning_and_recomputed(cache_here, capfd,
                                                                      damage):
    entry = _stored_entry("crew-spectrum")
    reference = _outputs(runner.StudyOutcome("crew-spectrum", cache.load(entry.name)))
    capfd.readouterr()
    DAMAGE[damage](entry)
    assert cache.load(entry.name) is None
    lines = capfd.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("arcsec: warning: discarding damaged")
    assert not entry.exists()
    outcome = runner.run_named("crew-spectrum", use_cache=True)  # recomputed and stored
    assert _outputs(outcome) == reference
    assert cache.load(entry.name) is not None


# --- keys ------------------------------------------------------------------------------------

def test_the_key_covers_the_numerical_library_versions(monkeypatch):
    before = cache.cache_key("plant-checks", {})
    real = importlib.metadata.version
    for lib in cache.LIBRARIES:
        monkeypatch.setattr(importlib.metadata, "version",
                            lambda name, lib=lib: "0.0-other" if name == lib else real(name))
        cache.code_and_params_digest.cache_clear()
        assert cache.cache_key("plant-checks", {}) != before, lib
    monkeypatch.undo()
    cache.code_and_params_digest.cache_clear()
    assert cache.cache_key("plant-checks", {}) == before


def test_keys_and_sweep_stores_cover_the_replacement_parameter_file(tmp_path):
    edited = tmp_path / "iog.toml"
    edited.write_text((PARAMS_DIR / "iog.toml").read_text().replace('"2390 kg"', '"2400 kg"'))
    same = tmp_path / "same.toml"
    same.write_bytes((PARAMS_DIR / "iog.toml").read_bytes())
    config = payload_sensitivity.Config()
    default = (cache.cache_key("plant-checks", {}), payload_sensitivity.store_dir(config))
    with replacing_params(edited):
        replaced = (cache.cache_key("plant-checks", {}), payload_sensitivity.store_dir(config))
    with replacing_params(same):
        copied = (cache.cache_key("plant-checks", {}), payload_sensitivity.store_dir(config))
    assert replaced[0] != default[0] and replaced[1] != default[1]
    assert copied[0] != replaced[0] and copied[1] != replaced[1]


# --- the cache folder ------------------------------------------------------------------------

def test_the_default_cache_folder_is_per_user_not_the_working_directory(monkeypatch, tmp_path):
    monkeypatch.delenv("ARCSEC_CACHE_DIR")
    monkeypatch.chdir(tmp_path)
    folder = cache.cache_dir()
    assert folder.is_absolute() and "arcsec" in folder.parts
    assert tmp_path not in folder.parents and folder != tmp_path


def test_an_empty_cache_variable_is_an_error(monkeypatch):
    monkeypatch.setenv("ARCSEC_CACHE_DIR", "")
    with pytest.raises(ParamError, match="ARCSEC_CACHE_DIR: is empty"):
        cache.cache_dir()


@pytest.mark.parametrize("where", ["a file", "under a file"])
def test_a_cache_that_cannot_be_written_is_skipped_with_one_warning(tmp_path, monkeypatch,
                                                                     capfd, fresh_runs, where):
    blocker = tmp_path / "blocker"
    blocker.write_text("not a folder")
    monkeypatch.setenv("ARCSEC_CACHE_DIR", str(blocker if where == "a file"
                                               else blocker / "cache"))
    outcome = runner.run_named("plant-checks", use_cache=True)
    assert outcome.error is None
    lines = capfd.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("arcsec: warning: cannot write cache entry")
    assert blocker.read_text() == "not a folder"


def test_a_sweep_store_that_cannot_be_written_falls_back_with_one_warning(tmp_path, monkeypatch,
                                                                         capfd):
    blocker = tmp_path / "blocker"
    blocker.write_text("not a folder")
    monkeypatch.setenv("ARCSEC_CACHE_DIR", str(blocker))
    config = payload_sensitivity.Config(n_per_option=2, chunk_size=2, executor="serial")
    result = payload_sensitivity.run(config)
    lines = capfd.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("arcsec: warning: cannot use the sweep store")
    assert result.tables["summary"][1].payloads.tolist() == [2, 2, 2]
    assert "not kept" in result.notes[-1]
    reference = payload_sensitivity.run(payload_sensitivity.Config(
        n_per_option=2, chunk_size=2, executor="serial", store_dir=str(tmp_path / "store")))
    assert reference.tables["summary"][1].equals(result.tables["summary"][1])


def test_cache_info_and_clear(cache_here, capsys):
    from arcsec.cli import main

    _stored_entry("plant-checks")
    assert main(["cache", "info", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["folder"] == str(cache_here) and info["results"] == 1 and info["bytes"] > 0
    assert main(["cache", "clear"]) == 0
    assert capsys.readouterr().out.startswith("removed 1 entries")
    assert main(["cache", "info", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["results"] == 0
