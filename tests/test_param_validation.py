"""Every parameter-validation rule, exercised through the ``arcsec`` CLI (exit status 2)."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsec.cli import main


def run_cli(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def expect_error(capsys, argv, *needles):
    rc, _, err = run_cli(capsys, *argv)
    assert rc == 2, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in err, f"{needle!r} not in {err!r}"
    return err


def test_unknown_key_suggests_nearest(capsys, param_file):
    path = param_file("iog.toml", lambda t: t.replace("m4 = {", "m44 = {"))
    expect_error(capsys, ["plant", "iog", "--params", str(path)],
                 str(path), "mass.m44", "did you mean 'mass.m4'")


def test_missing_key(capsys, param_file):
    path = param_file("iog.toml", lambda t: "\n".join(
        line for line in t.splitlines() if not line.startswith("m5 =")))
    expect_error(capsys, ["plant", "iog", "--params", str(path)], "mass.m5", "missing key")


def test_wrong_dimension(capsys, param_file):
    path = param_file("iog.toml", lambda t: t.replace('"195 kg"', '"195 m"'))
    expect_error(capsys, ["plant", "iog", "--params", str(path)],
                 "mass.m4", "dimension [length]", "expected mass")


def test_non_positive_mass(capsys, param_file):
    path = param_file("iog.toml", lambda t: t.replace('"195 kg"', '"-195 kg"'))
    expect_error(capsys, ["plant", "iog", "--params", str(path)],
                 "mass.m4", "out of range", "> 0")


def test_inertia_triangle_inequality(capsys, param_file):
    # the OCR's J3x = 3.3e6 breaks it: 4.29e4 + 4.42e4 < 3.3e6
    path = param_file("iog.toml", lambda t: t.replace("[3.63e3, 4.29e4, 4.42e4]",
                                                       "[3.3e6, 4.29e4, 4.42e4]"))
    expect_error(capsys, ["plant", "iog", "--params", str(path)],
                 "inertia.J3", "triangle inequality")


def test_inertia_not_positive_definite(capsys, param_file):
    tensor = "[[100, 200, 0], [200, 100, 0], [0, 0, 150]]"
    path = param_file("iog.toml", lambda t: t.replace("[74.63, 100.4, 74.63]", tensor))
    expect_error(capsys, ["plant", "iog", "--params", str(path)],
                 "inertia.J5", "not positive definite")


@pytest.mark.parametrize("bad", ['"nan kg"', '"inf kg"'])
def test_nan_and_inf(capsys, param_file, bad):
    path = param_file("iog.toml", lambda t: t.replace('"195 kg"', bad))
    expect_error(capsys, ["plant", "iog", "--params", str(path)], "mass.m4", "not finite")


def test_malformed_toml(capsys, param_file):
    path = param_file("iog.toml", lambda t: t.replace("[mass]", "[mass", 1))
    expect_error(capsys, ["plant", "iog", "--params", str(path)], str(path), "malformed TOML")


def test_entry_without_source(capsys, param_file):
    path = param_file("iog.toml", lambda t: t.replace(
        'm4 = { value = "195 kg", source = "Table 2-1 (L1930)" }', 'm4 = { value = "195 kg" }'))
    expect_error(capsys, ["plant", "iog", "--params", str(path)], "mass.m4", "no 'source'")


def test_unknown_kind(capsys, param_file):
    path = param_file("iog.toml", lambda t: t.replace('kind = "ips-iog"', 'kind = "ips-iogg"'))
    expect_error(capsys, ["plant", "iog", "--params", str(path)], "meta.kind", "ips-iog")


def test_damping_ratio_and_angle_ranges(capsys):
    expect_error(capsys, ["plant", "iog", "--set", "pointing.look_angle=200 deg"],
                 "pointing.look_angle", "-180 deg to 180 deg")


@pytest.mark.parametrize("setting, needles", [
    ("mass.m44=1 kg", ("unknown key", "did you mean 'mass.m4'")),
    ("mass.m4=-1kg", ("out of range",)),
    ("mass.m4=3 furlong", ("dimension [length]",)),
    ("inertia.J6=[10, 10, 30]", ("triangle inequality",)),
    ("mass.m4", ("expected KEY=VALUE",)),
])
def test_overrides_are_validated(capsys, setting, needles):
    expect_error(capsys, ["plant", "iog", "--set", setting], *needles)


def test_unit_conversion_at_the_edge(capsys):
    import json

    rc, out, _ = run_cli(capsys, "plant", "sepb", "--json", "--set",
                         "geometry.r2=[0, 0, 1.26] in", "--set", "mass.m4=1488.1 lb")
    assert rc == 0
    params = json.loads(out)["params"]
    assert params["geometry.r2"]["value"][2] == pytest.approx(0.032004)
    assert params["mass.m4"]["value"] == pytest.approx(675.0, rel=1e-4)
    assert params["geometry.r2"]["source"] == "--set"


def test_run_with_a_bad_params_file_exits_2(capsys, param_file, tmp_path):
    path = param_file("sepb.toml", lambda t: t.replace('"675 kg"', '"-675 kg"'))
    expect_error(capsys, ["run", "sepb-cm-offset", "--params", str(path), "--out",
                          str(tmp_path)], str(path), "mass.m4", "> 0")


def test_bare_numbers_and_glued_units_in_set(capsys):
    import json

    rc, out, _ = run_cli(capsys, "plant", "iog", "--json", "--set", "mass.m4=200",
                         "--set", "pointing.look_angle=1.2e1deg")
    assert rc == 0
    params = json.loads(out)["params"]
    assert params["mass.m4"]["value"] == 200.0  # in the file's unit, kg
    assert params["pointing.look_angle"]["value"] == pytest.approx(np.deg2rad(12.0))


_FUZZ_TEXT = st.one_of(
    st.text(max_size=30),
    st.builds(lambda x, u: f"{x!r} {u}", st.floats(), st.sampled_from(
        ["kg", "lb", "g", "m", "percent", "", "kg*m", "1/s", "kg^2", "(kg)", "mg/1000"])),
    st.lists(st.floats(), max_size=4).map(lambda xs: f"{xs} kg"),
)


@functools.cache
def _iog():
    from arcsec.plants.registry import plant_params

    return plant_params("iog")


@settings(max_examples=200, deadline=None)
@given(_FUZZ_TEXT)
def test_any_mass_text_is_read_sanely_or_refused(text):
    """Fuzz: every text is refused with a ParamError or gives a mass in the sane range."""
    from arcsec.plants.params import ParamError
    from arcsec.plants.units import SANE_RANGES

    try:
        mass = _iog().with_overrides({"mass.m4": text})["mass.m4"]
    except ParamError as exc:
        assert exc.key == "mass.m4" and exc.file == "--set"
        return
    lo, hi = SANE_RANGES["mass"]
    assert isinstance(mass, float) and lo <= mass <= hi
