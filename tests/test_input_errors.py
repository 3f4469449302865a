"""Bad input at every entry point (issue 21): exit 2, one line, no traceback, JSON under --json.

Each test is one probe of the issue's list, run through ``arcsec.cli.main`` as a
user would type it. Inputs are checked before any study runs, so ``run`` probes
use ``--check`` or fail before the study starts; none runs a full study.
"""

from __future__ import annotations

import errno
import json
import re

import pytest

from arcsec.cli import main
from arcsec.plants.registry import PARAMS_DIR

IOG = PARAMS_DIR / "iog.toml"
JSON_KEYS = {"error", "file", "key", "allowed"}


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ARCSEC_CACHE_DIR", str(tmp_path / "cache"))


#: A timestamped progress line (a study that ran before its output could be written).
PROGRESS = re.compile(r"\d\d:\d\d:\d\d ")


def expect_input_error(capsys, argv, *needles, json_too=True, ran=False):
    """Run ``argv`` plain (and with ``--json``): exit 2, one stderr line holding ``needles``.

    With ``ran`` the study ran first, and its progress lines are set aside.
    """
    for extra in ([], ["--json"]) if json_too else ([],):
        rc = main([*argv, *extra])
        out, err = capsys.readouterr()
        lines = [line for line in err.splitlines() if line.strip()
                 and not (ran and PROGRESS.match(line))]
        assert rc == 2, err
        assert len(lines) == 1, err
        assert "Traceback" not in err
        assert lines[0].startswith("arcsec: error: ")
        for needle in needles:
            assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"
        if extra:
            error = json.loads(out)
            assert set(error) == JSON_KEYS
            assert error["error"] == lines[0].removeprefix("arcsec: error: ")
    return lines[0]


def edited(tmp_path, text: str, name: str = "edited.toml", source=IOG):
    """A copy of ``source`` with the first ``"195 kg"`` (IOG m4) replaced by ``text``."""
    original = source.read_text()
    new = original.replace('"195 kg"', text, 1)
    assert new != original
    path = tmp_path / name
    path.write_text(new)
    return path


# --- tracebacks instead of exit 2 ---------------------------------------------------------

def test_params_is_a_directory(capsys, tmp_path):
    expect_input_error(capsys, ["plant", "iog", "--params", str(tmp_path)],
                       str(tmp_path), "is a directory")


def test_params_is_a_binary_file(capsys, tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(bytes(range(256)))
    expect_input_error(capsys, ["plant", "iog", "--params", str(path)], str(path), "binary")


def test_params_with_a_latin1_byte_in_a_comment(capsys, tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b"# caf\xe9\n" + IOG.read_bytes())
    expect_input_error(capsys, ["plant", "iog", "--params", str(path)],
                       str(path), "not UTF-8", "0xe9", "line 1")


def test_params_that_is_not_a_regular_file(capsys):
    expect_input_error(capsys, ["plant", "iog", "--params", "/dev/zero"], "/dev/zero",
                       "not a regular file")


def test_unclosed_bracket_in_a_value(capsys, tmp_path):
    path = edited(tmp_path, '"[195 kg"')
    expect_input_error(capsys, ["plant", "iog", "--params", str(path)],
                       str(path), "mass.m4", "unclosed '['")


def test_unclosed_bracket_in_set(capsys):
    expect_input_error(capsys, ["plant", "iog", "--set", "geometry.r2=[0, 0, 1.26 in"],
                       "--set", "geometry.r2", "unclosed '['")


def test_unclosed_bracket_in_a_study_setting(capsys):
    expect_input_error(capsys, ["run", "iog-look-angle", "--check", "--set",
                                "look_angles_deg=[0, 45"], "look_angles_deg", "unclosed '['")


@pytest.mark.parametrize("where", ["file", "--set"])
def test_power_expression_is_not_evaluated(capsys, tmp_path, where):
    argv = (["plant", "iog", "--params", str(edited(tmp_path, '"10**400 kg"'))]
            if where == "file" else ["plant", "iog", "--set", "mass.m4=10**400 kg"])
    expect_input_error(capsys, argv, "mass.m4", "cannot read a quantity", "kg-compatible")


@pytest.mark.parametrize("value", ["__import__('os').getcwd()", "1 kg*(lambda: 1)()",
                                   "1 kg; import os", "{1: 2} kg"])
def test_code_like_set_value(capsys, value):
    expect_input_error(capsys, ["plant", "iog", "--set", f"mass.m4={value}"],
                       "--set", "mass.m4", "cannot read a quantity")


def test_plant_with_a_params_file_of_another_kind(capsys):
    path = PARAMS_DIR / "iog_two_body.toml"
    expect_input_error(capsys, ["plant", "iog", "--params", str(path)],
                       "meta.kind", "'two-body'", "'ips-iog'")


def test_out_is_a_file(capsys, tmp_path):
    path = tmp_path / "a-file"
    path.write_text("")
    expect_input_error(capsys, ["run", "gain-functions", "--out", str(path)],
                       "--out", "is a file")


def test_out_under_proc(capsys):
    expect_input_error(capsys, ["run", "gain-functions", "--out", "/proc/arcsec-out"],
                       "--out", "system folder")


def test_out_on_a_read_only_mount(capsys, tmp_path, monkeypatch):
    from arcsec.studies.framework import runner

    def read_only(*_args, **_kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(runner.tempfile, "TemporaryFile", read_only)
    expect_input_error(capsys, ["run", "gain-functions", "--out", str(tmp_path / "o")],
                       "--out", "Read-only file system")


def test_out_on_a_full_disk(capsys, tmp_path, monkeypatch):
    from arcsec.studies.framework import runner

    def full(*_args, **_kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(runner, "write_outcome", full)
    expect_input_error(capsys, ["run", "gain-functions", "--out", str(tmp_path / "o")],
                       "--out", "No space left on device", ran=True)


# --- study settings -------------------------------------------------------------------------

@pytest.mark.parametrize("study, setting, needles", [
    ("iog-look-angle", "bandwidth_hz=abc", ("bandwidth_hz", "'abc'", "> 0")),
    ("iog-look-angle", "look_angles_deg=(a,b)", ("look_angles_deg", "item 1 'a'")),
    ("payload-sensitivity", "n_per_option=1.5", ("n_per_option", "not an integer")),
    ("iog-look-angle", "bandwidth_hz=nan", ("bandwidth_hz", "not finite")),
    ("iog-look-angle", "bandwidth_hz=-2", ("bandwidth_hz", "out of range", "> 0")),
    ("iog-look-angle", "bandwidth_hz=0", ("bandwidth_hz", "out of range", "> 0")),
    ("iog-look-angle", "look_angles_deg=0,400", ("look_angles_deg", "item 2 '400'",
                                                 "<= 360 deg")),
    ("payload-sensitivity", "n_per_option=-5", ("n_per_option", "out of range", ">= 1")),
    ("payload-sensitivity", "mass_kg=(1,2,3)", ("mass_kg", "3 items, expected 2")),
    ("iog-look-angle", "look_angles_deg=", ("look_angles_deg", "no items")),
    ("flex-codesign", "joint_codesign=maybe", ("joint_codesign", "true or false")),
    ("fp-pointing", "bandwidths_hz=1e999", ("bandwidths_hz", "not finite")),
    ("iog-look-angle", "bandwith_hz=2", ("unknown study setting", "did you mean "
                                         "'bandwidth_hz'")),
    ("iog-look-angle", "foo", ("expected KEY=VALUE",)),
])
def test_bad_study_setting(capsys, study, setting, needles):
    expect_input_error(capsys, ["run", study, "--check", "--set", setting], "--set", *needles)


@pytest.mark.parametrize("option, value, needles", [
    ("--workers", "-1", ("workers", "out of range", ">= 0")),
    ("--workers", "two", ("workers", "not an integer")),
    ("--executor", "threads", ("executor", "local, dask, serial")),
])
def test_bad_executor_option(capsys, option, value, needles):
    expect_input_error(capsys, ["run", "payload-sensitivity", "--check", option, value],
                       option, *needles)


def test_executor_option_on_a_study_without_a_sweep(capsys):
    expect_input_error(capsys, ["run", "iog-look-angle", "--check", "--workers", "2"],
                       "--workers", "no sweep executor", "payload-sensitivity")


def test_a_valid_bandwidth_runs_without_a_failed_seed_comparison(capsys, tmp_path):
    assert main(["run", "gain-functions", "--set", "bandwidth_hz=1.0",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "seed comparisons: 1 reproduced" in out  # H11 only: Table 2-5 is for 2 Hz


def test_unknown_study_suggests_the_nearest(capsys):
    expect_input_error(capsys, ["run", "iog-look-angel"], "iog-look-angel",
                       "did you mean 'iog-look-angle'")


# --- silent acceptance ----------------------------------------------------------------------

@pytest.mark.parametrize("value, needles", [
    ("true", ("mass.m4", "boolean true")),
    ('"kg"', ("mass.m4", "'kg' is not a number")),
    ('"1e300 kg"', ("mass.m4", "sane range of mass", "1e-06 to 1e+09 kg")),
    ('"1e-300 kg"', ("mass.m4", "sane range of mass")),
    ('[195, true]', ("mass.m4", "not all numbers")),
])
def test_values_that_were_accepted_silently(capsys, tmp_path, value, needles):
    path = edited(tmp_path, value)
    expect_input_error(capsys, ["plant", "iog", "--params", str(path)], str(path), *needles)


@pytest.mark.parametrize("setting, needles", [
    ("suspension_34.K=[1e300, 1e300, 1e300] N/m", ("sane range of stiffness",)),
    ("suspension_34.K=[1e-300, 1e-300, 1e-300] N/m", ("sane range of stiffness",)),
    ("mass.m4=1e999 kg", ("not finite",)),
    ("mass.m4=kg", ("'kg' is not a number",)),
    ("mass.m4=true", ("'true' is not a number",)),
])
def test_set_values_that_were_accepted_silently(capsys, setting, needles):
    expect_input_error(capsys, ["plant", "iog", "--set", setting], "--set", *needles)


def test_percent_is_converted_to_its_value(capsys, tmp_path):
    from arcsec.plants.params import load_params
    from arcsec.plants.registry import SCHEMAS

    source = PARAMS_DIR / "calibration.toml"
    text = source.read_text()
    assert 'damping = { value = "0.7"' in text
    for given, value in (("0.7 percent", 0.007), ("70 percent", 0.7), ("70 %", 0.7)):
        path = tmp_path / "calibration.toml"
        path.write_text(text.replace('damping = { value = "0.7"',
                                     f'damping = {{ value = "{given}"', 1))
        assert load_params(path, SCHEMAS)["gyro.damping"] == pytest.approx(value)
    path.write_text(text.replace('damping = { value = "0.7"', 'damping = { value = "170 %"', 1))
    expect_input_error(capsys, ["run", "crew-spectrum", "--check", "--params", str(path)],
                       "gyro.damping", "out of range", "0 to 1")


def test_false_is_false(capsys):
    from arcsec.studies.framework.base import apply_sets
    from arcsec.studies.ips import flex_codesign

    for text, value in (("False", False), ("false", False), ("no", False), ("True", True)):
        assert apply_sets(flex_codesign.Config(), {"joint_codesign": text}).joint_codesign is value
    assert main(["run", "flex-codesign", "--check", "--set", "joint_codesign=False"]) == 0


@pytest.mark.parametrize("studies, needles", [
    ("", ("--studies", "empty study name")),
    (",", ("--studies", "empty study name")),
    ("plant-checks,nosuch", ("nosuch", "unknown study")),
])
def test_report_studies_are_checked_before_any_runs(capsys, tmp_path, studies, needles):
    out = tmp_path / "report"
    expect_input_error(capsys, ["report", "--studies", studies, "--out", str(out)],
                       *needles, json_too=False)
    assert not (out / "plant-checks").exists()  # nothing ran


# --- a hang, and what reaches the terminal --------------------------------------------------

@pytest.mark.parametrize("argv", [
    ["run", "iog-look-angle", "--check", "--set", "bandwidth_hz=" + "1" * 100_000],
    ["plant", "iog", "--set", "mass.m4=" + "1" * 100_000 + " kg"],
    ["plant", "iog", "--set", "mass.m4=0." + "1" * 100_000 + " kg"],
])
def test_a_100000_digit_number_is_refused_at_once(capsys, argv):
    expect_input_error(capsys, argv, "too long")


def test_escape_sequences_in_a_title_are_not_printed(capsys, tmp_path):
    text = IOG.read_text()
    path = tmp_path / "esc.toml"
    # TOML escapes: the title itself holds ESC [2J (clear screen), ESC [31m (red) and BEL
    path.write_text(text.replace('title = "', 'title = "\\u001b[2J\\u001b[31m\\u0007', 1))
    assert main(["plant", "iog", "--params", str(path)]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out
    assert out.startswith("iog: [2J[31mInside-Out Gimbal")


def test_escape_sequences_in_an_error_are_not_printed(capsys):
    line = expect_input_error(capsys, ["plant", "iog", "--set", "mass.m4=\x1b[31m1 kg"],
                              "mass.m4")
    assert "\x1b" not in line


# --- beyond the list: what else a user can type or point at -------------------------

def test_deeply_nested_toml(capsys, tmp_path):
    path = edited(tmp_path, "[" * 5000 + "1" + "]" * 5000)
    expect_input_error(capsys, ["plant", "iog", "--params", str(path)], str(path),
                       "nested too deeply")


@pytest.mark.parametrize("command", [["plant", "iog"], ["run", "gain-functions", "--check"]])
def test_empty_params_name(capsys, command):
    expect_input_error(capsys, [*command, "--params", ""], "--params", "empty file name")


def test_overlong_out(capsys, tmp_path):
    expect_input_error(capsys, ["run", "gain-functions", "--check", "--out",
                                str(tmp_path / ("a" * 300))], "--out", "File name too long")


def test_dask_without_a_scheduler(capsys):
    expect_input_error(capsys, ["run", "payload-sensitivity", "--check", "--executor", "dask"],
                       "--scheduler", "tcp://")


def test_folder_setting_under_proc(capsys):
    expect_input_error(capsys, ["run", "payload-sensitivity", "--check", "--set",
                                "store_dir=/proc/sweeps"], "--set store_dir", "system folder")


@pytest.mark.parametrize("study, setting, needles", [
    ("sensor-noise", "mc_option=xyz", ("mc_option", "one of iog, sepb, fp")),
    ("iog-slewing", "sweep_axis=x", ("sweep_axis", "one of -y, 45deg, 45deg-per-axis")),
    ("iog-slewing", "profiles=1,3", ("profiles", "item 2 '3'", "one of 1, 2")),
    ("flex-codesign", "rows=iog-gimbal,nosuch", ("rows", "item 2 'nosuch'")),
    ("sampling-quantisation", "options=iog,xx", ("options", "item 2 'xx'")),
])
def test_text_settings_take_only_their_choices(capsys, study, setting, needles):
    expect_input_error(capsys, ["run", study, "--check", "--set", setting], *needles)


def test_set_takes_a_tensor_and_units_glued_to_numbers(capsys):
    import numpy as np

    tensor = "[[80, 1, 0], [1, 100, 0], [0, 0, 90]] kg*m^2"
    assert main(["plant", "iog", "--json", "--set", f"inertia.J5={tensor}",
                 "--set", "mass.m4=1e3g"]) == 0
    params = json.loads(capsys.readouterr().out)["params"]
    assert np.array_equal(params["inertia.J5"]["value"],
                          [[80.0, 1.0, 0.0], [1.0, 100.0, 0.0], [0.0, 0.0, 90.0]])
    assert params["mass.m4"]["value"] == pytest.approx(1.0)  # 1e3 g
