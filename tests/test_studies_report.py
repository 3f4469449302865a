"""Studies reproduce their seed numbers and the runner isolates failures.

The rendered report is tested in test_report_render.py (synthetic results) and
test_report_browser.py (the real report in poppler and Chromium).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from arcsec.reports.render import render_html
from arcsec.studies.framework import register
from arcsec.studies.framework.base import (
    DEVIATES,
    FITTED,
    REPRODUCED,
    UNEXPLAINED,
    SeedComparison,
)
from arcsec.studies.framework.runner import outcome_json, run_named
from arcsec.studies.ips import iog_two_body
from arcsec.studies.registry import STUDIES

#: Studies that go beyond the seed (co-design, filters, Section 7 effects): no seed number.
BEYOND_THE_SEED = {"sizing", "flex-codesign", "sensor-noise", "sampling-quantisation",
                   "friction-wire",
                   "pointing-budget"}


@pytest.mark.slow
def test_every_study_runs_and_reports_seed_comparisons(outcomes):
    for name, outcome in outcomes.items():
        assert outcome.error is None, f"{name}: {outcome.error}"
        assert outcome.result.comparisons or name in BEYOND_THE_SEED, name
        for c in outcome.result.comparisons:
            assert c.status != UNEXPLAINED, f"{name}: {c.item} is off and nobody says why"
            if c.status == REPRODUCED:
                assert register.agrees(name, c), c


@pytest.mark.parametrize("study, item", [
    ("iog-two-body-stability", "H7 unstable pair Re"),
    ("iog-two-body-stability", "H7 unstable pair Im"),
    ("iog-two-body-stability", "eq (44) bracket 2, s^0 coefficient"),
])
def test_named_items_are_reproduced(outcomes, study, item):
    found = {c.item: c for c in outcomes[study].result.comparisons}
    assert found[item].status == REPRODUCED


def test_two_body_deviation_is_pinned(outcomes):
    """The seed's 'x15' restoring stiffness is not what the model gives: pin our value."""
    c = {c.item: c for c in outcomes["iog-two-body-stability"].result.comparisons}[
        "set-1 stiffness factor that restores stability"]
    assert c.status == DEVIATES
    assert c.ours == pytest.approx(11.126, abs=2e-3)
    table = outcomes["iog-two-body-stability"].result.tables["parametric"][1]
    nominal = table[(table.stiffness_factor == 1.0) & (table.damping_factor == 1.0)]
    assert not nominal.iloc[0].set1_stable        # unstable at nominal (H7)
    assert table[table.case == "K_I = 0"].iloc[0].all_stable
    k08 = table[(table.stiffness_factor == 0.8) & (table.damping_factor == 1.0)].iloc[0]
    d15 = table[(table.stiffness_factor == 1.0) & (table.damping_factor == 1.5)].iloc[0]
    assert k08.set1_stable and d15.set1_stable


def test_json_is_deterministic(outcomes, fresh_runs):
    again = run_named("iog-two-body-stability")
    assert outcome_json(again) == outcome_json(outcomes["iog-two-body-stability"])
    data = json.loads(outcome_json(again))
    assert {"item", "seed", "ours", "rel_dev", "status", "note"} <= set(
        data["seed_comparisons"][0])


def test_a_failing_study_does_not_sink_the_others(monkeypatch, fresh_runs):
    def boom(config):
        raise RuntimeError("deliberate failure")

    monkeypatch.setattr(iog_two_body, "run", boom)
    outcome = run_named("iog-two-body-stability")
    assert outcome.result is None and "deliberate failure" in outcome.error
    html = render_html([outcome, run_named("gain-functions")])
    assert "This study failed" in html and "deliberate failure" in html
    assert "H11" in html


def test_judged_comparisons_explain_a_deviation():
    assert SeedComparison.judged("x", 1.0, 1.05, "-", 0.1, "t", "why").status == REPRODUCED
    off = SeedComparison.judged("x", 1.0, 2.0, "-", 0.1, "t", "why")
    assert off.status == DEVIATES and off.note == "why"


def test_calibration_file_holds_the_fit(outcomes):
    """Studies read one calibrated file, and it holds what the calibration study fits."""
    from arcsec.plants.ips.loops import calibrated

    fitted = outcomes["calibration"].result.tables["fitted"][1]
    assert np.allclose(fitted.fitted, fitted.file, rtol=1e-6)
    assert calibrated().crew_amplitude_n == pytest.approx(192.823, rel=1e-4)


def test_studies_read_the_calibrated_file(tmp_path):
    """Doubling B in a replacement calibration file doubles a study's error (no private copies)."""
    from arcsec.plants.ips.loops import calibrated
    from arcsec.plants.registry import SHARED_PARAMS, replacing_params

    text = SHARED_PARAMS["calibration"].read_text()
    doubled_file = tmp_path / "calibration.toml"
    amplitude = calibrated().crew_amplitude_n
    old = f'value = "{amplitude:.9g} N"'
    assert old in text
    doubled_file.write_text(text.replace(old, f'value = "{2 * amplitude:.9g} N"'))
    one_angle = {"look_angles_deg": "(0.0,)", "margin_look_angles_deg": "(0.0,)"}
    base = run_named("iog-look-angle", one_angle).result
    with replacing_params(doubled_file):
        doubled = run_named("iog-look-angle", one_angle).result
    h1 = {c.item: c for c in doubled.comparisons}["H1 IOG 0 deg, 2 Hz peak error"]
    assert h1.status == FITTED and h1.ours == pytest.approx(2.0, rel=1e-6)
    h1_base = {c.item: c for c in base.comparisons}["H1 IOG 0 deg, 2 Hz peak error"]
    assert h1_base.status == FITTED and h1_base.ours == pytest.approx(1.0, rel=1e-6)


def test_iog_look_angle_findings(outcomes):
    r = outcomes["iog-look-angle"].result
    table = r.tables["look_angle"][1]
    upto65 = table[table.look_angle_deg <= 65].sort_values("look_angle_deg")
    assert (upto65.peak_arcsec.diff().dropna() > 0).all()        # grows with look angle
    h2 = {c.item: c for c in r.comparisons}["H2 IOG 65 deg, 2 Hz peak error"]
    assert h2.status == FITTED and h2.ours == pytest.approx(14.93, rel=0.01)
    assert table.bandwidth_for_1arcsec_hz.iloc[0] == pytest.approx(2.0, rel=1e-3)
    for key in ("margins_0deg", "margins_65deg"):
        m = r.tables[key][1]
        assert m.stable.all()
        assert (m.gain_margin_db >= 17).all() and (m.phase_margin_deg >= 58).all()
        assert (m.disk_alpha >= 0.6).all() and (m.delay_margin_s >= 0.06).all()


def test_cache_hits_skip_the_study_and_misses_on_change(tmp_path, monkeypatch, fresh_runs):
    from arcsec.studies.ips import crew_spectrum

    monkeypatch.setenv("ARCSEC_CACHE_DIR", str(tmp_path))
    first = run_named("crew-spectrum", use_cache=True)
    assert any(tmp_path.rglob("entry.json")) and not any(tmp_path.rglob("*.pkl"))

    def fail(config):
        raise AssertionError("the cache should have answered")

    monkeypatch.setattr(crew_spectrum, "run", fail)
    again = run_named("crew-spectrum", use_cache=True)
    assert outcome_json(again) == outcome_json(first)
    changed = run_named("crew-spectrum", {"pulse_interval_s": "1.0"}, use_cache=True)
    assert changed.result is None and "cache should have answered" in changed.error


@pytest.mark.slow
def test_every_table_caption_names_units(outcomes):
    """Runs every study (4.5 min of one worker), like the test above: in make test-slow."""
    for o in outcomes.values():
        for caption, _ in o.result.tables.values():
            assert "(" in caption, f"{o.name}: caption without units: {caption}"


def test_every_study_declares_its_shape_and_runs_as_a_module(tmp_path):
    import subprocess
    import sys

    for name, module in STUDIES.items():
        assert module.NAME == name and module.REPRODUCES and module.TITLE
        assert callable(module.run) and dataclasses.is_dataclass(module.Config), name
    done = subprocess.run([sys.executable, "-m", "arcsec.studies", "gain-functions", "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "gain-functions" / "result.json").is_file()
