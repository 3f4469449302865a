"""The ``arcsec`` command: list, plant (text and the --json contract), run's output and help."""

from __future__ import annotations

import collections
import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from arcsec.cli import main
from arcsec.plants.registry import PLANTS

ROOT = Path(__file__).resolve().parents[1]


def test_list_names_every_plant(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in PLANTS:
        assert name in out


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_plant_json_contract(capsys, name):
    assert main(["plant", name, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"name", "states", "inputs", "outputs", "poles", "modes", "params"} <= set(data)
    assert data["name"] == name
    assert len(data["poles"]) == len(data["states"])
    assert all(len(p) == 2 for p in data["poles"])
    assert all({"freq_hz", "damping", "dominant"} <= set(m) for m in data["modes"])
    for entry in data["params"].values():
        assert {"value", "unit", "source"} <= set(entry)
    # the passive structures are stable, or free modes numerically at the origin (the
    # force-driven slider of the leveling mechanism is open-loop unstable: not checked)
    poles = np.array(data["poles"])
    if not name.startswith("leveling"):
        assert np.all(poles[:, 0] < 1e-4 * np.abs(poles).max())


def test_set_keys_are_the_params_keys(capsys):
    assert main(["plant", "iog", "--json"]) == 0
    keys = json.loads(capsys.readouterr().out)["params"]
    assert "pointing.look_angle" in keys
    assert main(["plant", "iog", "--json", "--set", "pointing.look_angle=65 deg"]) == 0
    look = json.loads(capsys.readouterr().out)["params"]["pointing.look_angle"]
    assert look["value"] == pytest.approx(np.deg2rad(65))
    assert look["unit"] == "rad"


def test_plant_text_output_is_readable(capsys):
    assert main(["plant", "iog"]) == 0
    out = capsys.readouterr().out
    assert "54 states" in out and "hinge_Tx" in out and "los_theta_x" in out
    assert "corrected from the OCR" in out  # J3x correction is shown with its reason


def test_json_is_deterministic(capsys):
    main(["plant", "sepb", "--json"])
    first = capsys.readouterr().out
    main(["plant", "sepb", "--json"])
    assert capsys.readouterr().out == first


def test_unknown_plant_is_rejected(capsys):
    assert main(["plant", "iogg"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "did you mean 'iog'" in err


def test_version(capsys):
    from arcsec import __version__

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"arcsec {__version__}"


def test_help_imports_no_numerical_library():
    """``arcsec --help`` answers without numpy, pandas, control or pint (measured: 0.2 s)."""
    code = ("import sys\n"
            "from arcsec.cli import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "heavy = {'numpy', 'pandas', 'control', 'pint', 'scipy', 'matplotlib'}\n"
            "print(sorted(heavy & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONPATH": str(ROOT)}).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_run_help_lists_every_study(capsys):
    from arcsec.studies.catalog import TITLES

    with pytest.raises(SystemExit) as exc:
        main(["run", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name, title in TITLES.items():
        assert f"  {name}" in out and title in out


def test_catalog_matches_the_registry():
    from arcsec.studies.catalog import TITLES
    from arcsec.studies.registry import STUDIES

    assert list(TITLES) == list(STUDIES)
    assert all(TITLES[name] == module.TITLE for name, module in STUDIES.items())


def test_run_study_help_lists_its_settings(capsys):
    with pytest.raises(SystemExit):
        main(["run", "iog-look-angle", "--help"])
    out = capsys.readouterr().out
    assert "bandwidth_hz" in out and "float" in out and "default 2.0" in out
    assert "look_angles_deg" in out and "tuple[float, ...]" in out
    assert "default 0.0, 15.0, 30.0, 45.0, 55.0, 65.0, 75.0, 90.0" in out


def test_help_examples_work(capsys, tmp_path, monkeypatch):
    """Every example of ``arcsec --help``: plants run, studies are checked (``--check``)."""
    from arcsec.cli import EXAMPLES
    from arcsec.studies.framework.runner import check_study_names

    monkeypatch.chdir(tmp_path)
    lines = [line.strip() for line in EXAMPLES.splitlines()[1:] if line.strip()]
    assert lines
    for line in lines:
        argv = shlex.split(line)[1:]
        if argv[0] == "report":
            assert check_study_names(argv[argv.index("--studies") + 1].split(","))
        elif "--help" in argv:
            with pytest.raises(SystemExit) as exc:
                main(argv)
            assert exc.value.code == 0, line
        else:
            assert main(argv + (["--check"] if argv[0] == "run" else [])) == 0, line
        capsys.readouterr()


def test_run_prints_the_key_table_notes_and_comparison_counts(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("ARCSEC_CACHE_DIR", str(tmp_path / "cache"))
    assert main(["run", "gain-functions", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    out = captured.out.splitlines()
    result = json.loads((tmp_path / "gain-functions" / "result.json").read_text())
    table = result["tables"]["table_2_5"]
    assert table["caption"] in out  # the first table
    assert any(line.split() == ["axis", "gain", "J", "(kg*m^2)", "table", "2", "5", "table",
                                "2", "4", "rel", "dev"] for line in out)
    first = table["rows"][0]
    assert any(line.split()[:5] == [first[0], first[1], f"{first[2]:.4g}", f"{first[3]:.4g}",
                                    f"{first[4]:.4g}"] for line in out)
    assert any(result["notes"][0][:40] in line for line in out)
    counts = collections.Counter(c["status"] for c in result["seed_comparisons"])
    (line,) = [line for line in out if line.startswith("seed comparisons: ")]
    assert sorted(line.removeprefix("seed comparisons: ").split(", ")) == sorted(
        f"{n} {status}" for status, n in counts.items())
    # progress: timestamped lines on standard error when it is not a terminal
    assert re.search(r"^\d\d:\d\d:\d\d gain-functions: running$", captured.err, re.M)


def test_progress_is_timestamped_lines_off_a_terminal(capsys):
    from arcsec.studies.framework.progress import progress

    assert list(progress(range(3), "look angles")) == [0, 1, 2]
    err = capsys.readouterr().err.splitlines()
    assert re.fullmatch(r"\d\d:\d\d:\d\d look angles: 0/3", err[0])
    assert re.fullmatch(r"\d\d:\d\d:\d\d look angles: 3/3 done", err[-1])


def test_progress_is_a_bar_on_a_terminal(monkeypatch):
    from tqdm import tqdm

    from arcsec.studies.framework import progress

    monkeypatch.setattr(progress, "_on_terminal", lambda: True)
    bar = progress.progress([1, 2], "x")
    assert isinstance(bar, tqdm) and list(bar) == [1, 2]


@pytest.mark.parametrize("extra", [[], ["--json"]])
def test_python_m_studies_handles_bad_input_like_the_cli(extra):
    """``python -m arcsec.studies NAME`` is ``arcsec run NAME``: one line, exit 2, no traceback."""
    proc = subprocess.run([sys.executable, "-m", "arcsec.studies", "fp-pointing", "--set", "foo",
                           *extra], capture_output=True, text=True, cwd=ROOT,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("arcsec: error: --set: expected KEY=VALUE, got 'foo'")
    if extra:
        assert set(json.loads(proc.stdout)) == {"error", "file", "key", "allowed"}


def test_console_cells_and_labels():
    from arcsec.studies.framework.console import label, number, printable

    assert [number(v) for v in (1.99999, 0.333333, 12345.678, True, False, None,
                                float("nan"), float("inf"), 7, np.float64(2.5e-7))] == [
        "2", "0.3333", "1.235e+04", "yes", "no", "n/a", "n/a", "inf", "7", "2.5e-07"]
    assert label("k_y_Nm_per_rad") == "k y (N*m/rad)"
    assert label("peak_arcsec") == "peak (arcsec)"
    assert label("bandwidth_for_1arcsec_hz") == "bandwidth for 1arcsec (Hz)"
    assert printable("a\x1b[31mb\x07c\u202ed\te\n") == "a[31mbcd\te\n"


def test_a_long_key_table_is_cut_and_names_its_csv(tmp_path):
    import pandas as pd

    from arcsec.studies.framework.base import StudyResult
    from arcsec.studies.framework.console import MAX_ROWS, result_lines

    result = StudyResult("demo", "Demo", (), {})
    result.add_table("sweep", "A sweep", pd.DataFrame({"freq_hz": np.arange(20) * 0.5,
                                                       "ok": [True] * 20}))
    result.notes.append("One note.")
    lines = result_lines(result, tmp_path / "demo")
    assert lines[lines.index("A sweep") + 1] == "  freq (Hz)  ok"  # numbers right, text left
    rows = lines[lines.index("A sweep") + 2:]
    assert rows[:2] == ["          0  yes", "        0.5  yes"]
    assert rows[MAX_ROWS] == f"  ... {20 - MAX_ROWS} more rows in {tmp_path / 'demo' / 'sweep.csv'}"
    assert "- One note." in lines and lines[-1] == "seed comparisons: none"
