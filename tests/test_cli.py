"""The ``arcsec`` command: list, plant (text and the --json contract), and the stubs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from arcsec.cli import main
from arcsec.plants.registry import PLANTS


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
    with pytest.raises(SystemExit) as exc:
        main(["plant", "iogg"])
    assert exc.value.code == 2
