"""Every study runs to completion on a system that is not the seed's (issue 15).

For each registered study, hypothesis draws physically valid perturbations of
every built-in plant parameter file (masses and inertias x0.8-1.25, stiffnesses
x0.7-1.4, each factor drawn per file and per kind of quantity; see
:mod:`perturb`), writes them to ``tmp_path`` and runs the study with all of them
in place of the built-in files, on a reduced config (``REDUCED_SETS``) so the
studies not marked slow (``SLOW``) take about a minute of CPU together, two
systems each. The study must finish
without an error, carry no seed comparisons, say in one note that they were
left out (when it makes any), and record the perturbed files as its parameter
files.
"""

from __future__ import annotations

import contextlib
import itertools

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from perturb import perturbed_text

from arcsec.plants.registry import PARAMS_DIR, replacing_params
from arcsec.studies.framework.runner import run_named
from arcsec.studies.registry import STUDIES

#: The parameter files that describe a system (calibration.toml holds our fitted constants).
PLANT_FILES = sorted(p.name for p in PARAMS_DIR.glob("*.toml") if p.name != "calibration.toml")

#: ``--set`` overrides per study: small grids that keep each run to a few seconds while
#: still reaching the code paths (and seed comparisons) of the full config.
REDUCED_SETS: dict[str, dict[str, str]] = {
    "calibration": {"max_evaluations": "2"},
    "iog-look-angle": {"look_angles_deg": "(0.0, 65.0)", "margin_look_angles_deg": "(65.0,)"},
    "iog-suspension": {"factors": "(0.1, 1.0)", "look_angles_deg": "(0.0, 65.0)"},
    "iog-moment-arm": {"arms_m": "(1.0, 1.85, 3.0)", "bandwidths_hz": "(1.0, 2.0)"},
    "iog-two-body-stability": {"stiffness_factors": "(0.8, 0.9, 1.0)",
                               "damping_factors": "(1.0, 1.5)"},
    "iog-six-body-90": {"damping_factors": "(1.0,)", "t_end_s": "20.0"},
    "sepb-cm-offset": {"offsets_cm": "(0.5, 3.2)", "bandwidths_hz": "(1.0,)"},
    "fp-pointing": {"bandwidths_hz": "(0.5, 1.0)", "damping_factors": "(0.5, 1.0)",
                    "frequency_factors": "(1.0, 2.0)"},
    "flex-single-axis": {"inertia_ratios": "(1.6, 5.0, 70.0)"},
    "flex-table-4-1": {"margin_factors": "(1.5,)", "iog_pointing_factors": "(1.5, 2.0)",
                       "fig_4_3_bandwidths_hz": "(1.0, 2.0)", "sensitivity_hz": "(2.0, 20.0)",
                       "gyro_grid_hz": "(20.0,)", "torquer_grid_hz": "(100.0,)",
                       "cmg_grid_hz": "(14.0,)"},
    "flex-codesign": {"rows": "(iog-telescope, fp-case1-1arcsec)", "joint_codesign": "false",
                      "filter_mistuning": "(1.0,)",
                      "robust_damping_ratios": "(0.01,)", "robust_inertia_factors": "(1.0,)"},
    "iog-slewing": {"telescopes": "(slewing,)", "profiles": "(1,)", "axes": "(-y,)",
                    "sweep_fractions": "(0.0, 1.0)"},
    "payload-sensitivity": {"n_per_option": "10", "workers": "1"},
    "sensor-noise": {"mc_records": "4", "mc_record_s": "60.0", "windows_s": "(1.0, 10.0)"},
    "sampling-quantisation": {"rates_hz": "(20.0, 50.0, 100.0, 250.0)"},
    "friction-wire": {"coulomb_levels_nm": "(0.5, 2.0)", "viscous_levels_nms": "(1.0, 100.0)",
                      "harness_levels_nm_per_rad": "(10.0, 1000.0)", "t_end_s": "15.0",
                      "cycle_t_end_s": "100.0", "bisection_rtol": "0.05"},
    "calibration-validation": {"refit_targets": "(iog-telescope,)", "max_evaluations": "2"},
    "ocr-readings": {"fp_bandwidth": "false"},
    "ips-trade": {"payload_samples_per_option": "10"},
    "sizing": {"sensitivities": "false", "trade_factors": "(1.5,)"},
}

#: Studies that make no seed comparisons on these configs (so no "left out" note either).
NO_COMPARISONS = frozenset({"flex-codesign", "sensor-noise", "sampling-quantisation",
                            "friction-wire", "pointing-budget", "sizing"})

#: Studies above about 5 s of CPU per perturbed system on the reduced config (measured on
#: one core: calibration 17 s, iog-look-angle 8 s, sepb-cm-offset 7 s, spinup-errors 8 s
#: with its leveling dependency, sampling-quantisation 11 s, friction-wire 6 s,
#: pointing-budget 24 s; payload-sensitivity starts a sweep; calibration-validation,
#: ocr-readings and ips-trade read studies at their full size; sizing searches five
#: options). The others take 0.2-5 s.
SLOW = frozenset({"calibration", "iog-look-angle", "sepb-cm-offset", "spinup-errors",
                  "sampling-quantisation", "friction-wire", "payload-sensitivity",
                  "pointing-budget", "calibration-validation", "ocr-readings", "ips-trade",
                  "sizing"})

LEFT_OUT = "Seed comparisons left out"

_FACTOR = {"mass": (0.8, 1.25), "inertia": (0.8, 1.25), "stiffness": (0.7, 1.4)}


def _factors() -> st.SearchStrategy[dict[str, float]]:
    """One factor per kind of quantity, within the physically valid ranges above (never 1)."""
    return st.fixed_dictionaries({kind: st.floats(lo, hi).filter(lambda x: x != 1.0)
                                  for kind, (lo, hi) in _FACTOR.items()})


#: File name -> factors per kind: every plant file perturbed differently.
SYSTEMS = st.fixed_dictionaries({name: _factors() for name in PLANT_FILES})


def _cases():
    for name in STUDIES:
        marks = [pytest.mark.slow] if name in SLOW else []
        yield pytest.param(name, marks=marks, id=name)


@pytest.mark.parametrize("name", list(_cases()))
def test_study_runs_on_a_perturbed_system(name, tmp_path, fresh_runs, monkeypatch):
    examples = itertools.count()

    @settings(max_examples=2, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.function_scoped_fixture,
                                     HealthCheck.too_slow])
    @given(system=SYSTEMS)
    def check(system):
        folder = tmp_path / f"example-{next(examples)}"
        folder.mkdir()
        # A cache of its own per system: the payload sweep's store directory is keyed
        # by the built-in files only, so two perturbed systems would share it.
        monkeypatch.setenv("ARCSEC_CACHE_DIR", str(folder / "cache"))
        paths = {}
        for file_name, factors in system.items():
            text = (PARAMS_DIR / file_name).read_text()
            perturbed = perturbed_text(text, factors)
            assert perturbed != text, f"{file_name}: the perturbation changed nothing"
            paths[file_name] = folder / file_name
            paths[file_name].write_text(perturbed)
        with contextlib.ExitStack() as stack:
            kinds = {stack.enter_context(replacing_params(p)): p for p in paths.values()}
            outcome = run_named(name, REDUCED_SETS.get(name))
        assert outcome.error is None, f"{name} on {system}: {outcome.error}"
        result = outcome.result
        assert result.comparisons == []
        left_out = [n for n in result.notes if n.startswith(LEFT_OUT)]
        assert len(left_out) == (0 if name in NO_COMPARISONS else 1), result.notes
        assert {k: result.param_files[k]["path"] for k in kinds} == {
            k: str(p) for k, p in kinds.items()}

    check()
