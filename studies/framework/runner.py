"""Run studies by name, isolate failures, and write their results atomically.

``run_named(name, sets)`` returns a :class:`StudyOutcome`: the result, or the
error that stopped the study (so one failure does not sink a report).
``write_outcome`` writes ``<out>/<study>/result.json``, one CSV per table and
one SVG per figure, each through a temporary file and a rename. The CLI runs
with the on-disk cache (:mod:`arcsec.studies.framework.cache`); tests run without it.

A study that summarises others (``ips-trade``) reads their results through
:func:`result_of`. Each successful result is also kept for the life of the
process, keyed like the cache (study, config, parameter files, code), so a
study's dependencies are computed once per process: run first, they are
simply reused.
"""

from __future__ import annotations

import contextvars
import dataclasses
import json
import math
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arcsec.hints import did_you_mean
from arcsec.plants.params import ParamError
from arcsec.studies import calibration_targets
from arcsec.studies.framework import cache, deps, provenance, register
from arcsec.studies.framework.base import StudyResult, apply_sets, config_dict
from arcsec.studies.framework.figures import figure_svg
from arcsec.studies.framework.io import atomic_write
from arcsec.studies.registry import STUDIES


@dataclass
class StudyOutcome:
    name: str
    result: StudyResult | None
    error: str | None = None


def run_named(name: str, sets: dict[str, str] | None = None,
              use_cache: bool = False) -> StudyOutcome:
    """Run study ``name`` with ``--set`` style overrides; with ``use_cache`` reuse results."""
    if name not in STUDIES:
        raise KeyError(f"unknown study '{name}'{did_you_mean(name, STUDIES)} "
                       f"(have: {', '.join(STUDIES)})")
    module = STUDIES[name]
    config = apply_sets(module.Config(), sets or {})
    key = cache.cache_key(name, config_dict(config))
    if (hit := _stored(key, use_cache)) is not None:
        return StudyOutcome(name, hit)
    token = _USE_CACHE.set(use_cache)
    resolver = deps.RESOLVER.set(_resolver_for(module))
    try:
        start = time.perf_counter()
        result = _labelled(module.run(config))
        result.purpose = result.purpose or (module.__doc__ or "").strip()
        if use_cache:
            cache.store(key, result)
            cache.record_seconds(name, time.perf_counter() - start)
        _SESSION[key] = result
        return StudyOutcome(name, result)
    except Exception as exc:  # noqa: BLE001 - a failing study is reported, not raised
        detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        return StudyOutcome(name, None, detail)
    finally:
        deps.RESOLVER.reset(resolver)
        _USE_CACHE.reset(token)


def _stored(key: str, use_cache: bool) -> StudyResult | None:
    """The result of ``key`` computed in this process, or (``use_cache``) in the cache."""
    if (hit := _SESSION.get(key)) is not None:
        return hit
    if use_cache and (hit := cache.load(key)) is not None:
        _SESSION[key] = hit
        return hit
    return None


def cached_outcome(name: str) -> StudyOutcome | None:
    """Study ``name`` with its default settings, if this process or the cache has it."""
    key = cache.cache_key(name, config_dict(STUDIES[name].Config()))
    hit = _stored(key, True)
    return None if hit is None else StudyOutcome(name, hit)


def _labelled(result: StudyResult) -> StudyResult:
    """Record the parameter files; classify comparisons; keep them on seed runs only.

    Every comparison is classified by the seed register
    (:mod:`arcsec.studies.framework.register`); comparisons of calibration targets
    become ``fitted``
    (:mod:`arcsec.studies.calibration_targets`). When a parameter file in use is
    not the seed's own, the comparisons are dropped with one note: the tables
    then describe the user's system and have no seed to compare with.
    """
    result.param_files = provenance.files_in_use()
    relabelled = []
    for c in result.comparisons:
        c = register.classified(result.name, c)
        why = calibration_targets.fitted_reason(result.name, c.item)
        relabelled.append(c.as_fitted(why) if why else c)
    result.comparisons = relabelled
    if (kinds := provenance.non_seed_kinds(result.param_files)) and result.comparisons:
        files = ", ".join(f"{k}: {result.param_files[k]['path']}" for k in kinds)
        result.notes.append(f"Seed comparisons left out ({len(result.comparisons)}): the "
                            f"parameter files in use are not the seed's own ({files}).")
        result.comparisons = []
    return result


def _resolver_for(module):
    """The dependency resolver of one study: only the studies it declares in ``DEPENDS``."""
    declared = tuple(getattr(module, "DEPENDS", ()))

    def resolve(name: str, sets: dict[str, str] | None = None) -> StudyResult:
        if name not in declared:
            raise deps.DependencyError(f"study '{module.NAME}' reads '{name}' but does not "
                                       f"declare it in DEPENDS {declared}")
        return result_of(name, sets)

    return resolve


def result_of(name: str, sets: dict[str, str] | None = None) -> StudyResult:
    """The result of study ``name`` for a study that summarises it.

    Taken from this process's earlier runs or, when the calling run uses the
    cache, from the on-disk cache; computed otherwise. Raises
    :class:`~arcsec.studies.framework.deps.DependencyError` with the dependency's error
    when it fails.
    """
    outcome = run_named(name, sets, use_cache=_USE_CACHE.get())
    if outcome.result is None:
        raise deps.DependencyError(f"study '{name}' failed: {outcome.error}")
    return outcome.result


#: Successful results of this process, by cache key.
_SESSION: dict[str, StudyResult] = {}
#: Whether the study being run uses the on-disk cache (its dependencies then do too).
_USE_CACHE: contextvars.ContextVar[bool] = contextvars.ContextVar("use_cache", default=False)


def _strict(value):
    """Replace non-finite floats by the strings "nan", "inf", "-inf" (strict JSON)."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_strict(v) for v in value]
    if isinstance(value, np.generic):
        return _strict(value.item())
    return value


def outcome_json(outcome: StudyOutcome) -> str:
    """Deterministic strict JSON of an outcome (sorted keys; non-finite floats as strings)."""
    data = (outcome.result.to_json() if outcome.result is not None
            else {"name": outcome.name, "error": outcome.error})
    return json.dumps(_strict(data), indent=1, sort_keys=True, allow_nan=False) + "\n"


def run_and_print(name: str, sets: dict[str, str], out_dir: str | Path,
                  as_json: bool = False, params: str | None = None,
                  options: dict[str, str] | None = None, check_only: bool = False) -> int:
    """Check every input, run one study, write its files and print its key results.

    ``sets`` are ``--set`` study settings, ``options`` the executor options
    (``{"workers": "4"}``, from ``--workers`` etc.), ``params`` a parameter file
    that replaces the built-in file of its kind. All are checked before the
    study runs; bad input raises :class:`arcsec.plants.params.ParamError`. With
    ``check_only`` it stops there (exit status 0). Otherwise it prints the
    key table, the notes and the seed-comparison counts (or the JSON result)
    and returns the exit status: 0, or 1 when the study failed.
    """
    from contextlib import nullcontext

    from arcsec.plants.registry import replacing_params
    from arcsec.studies.framework.console import result_lines
    from arcsec.studies.framework.progress import status

    check_study_names([name])
    folder = check_out_dir(out_dir)
    cache.cache_dir()  # an empty ARCSEC_CACHE_DIR is refused before the study runs
    sets = {**sets, **checked_options(name, options or {})}
    check_config(apply_sets(STUDIES[name].Config(), sets))
    if params is not None and not params.strip():
        raise ParamError("--params", None, "empty file name", "a parameter file (TOML)")
    with replacing_params(params) if params is not None else nullcontext():
        if check_only:
            print(f"{name}: inputs ok")
            return 0
        status(f"{name}: running")
        start = time.monotonic()
        outcome = run_named(name, sets, use_cache=True)
        status(f"{name}: {'finished' if outcome.result else 'failed'} in "
               f"{time.monotonic() - start:.1f} s")
    path = save_outcome(outcome, folder)
    if as_json:
        sys.stdout.write(outcome_json(outcome))
    elif outcome.result is not None:
        lines = result_lines(outcome.result, folder / name)
        print("\n".join(lines + [f"wrote {path}"]))
    if outcome.error:
        from arcsec.studies.framework.console import printable

        print(printable(f"study '{name}' failed: {outcome.error}"), file=sys.stderr)
        return 1
    return 0


def save_outcome(outcome: StudyOutcome, folder: Path) -> Path:
    """:func:`write_outcome`, with a failed write (disk full, read-only) as a ParamError."""
    try:
        return write_outcome(outcome, folder)
    except OSError as exc:
        raise ParamError("--out", str(folder), f"cannot write the results "
                         f"({exc.strerror or exc})", "a writable folder") from None


#: Folders no results may be written under.
_SYSTEM_DIRS = (Path("/proc"), Path("/sys"), Path("/dev"))


def check_out_dir(out_dir: str | Path, origin: str = "--out") -> Path:
    """The output folder, created if need be; ParamError unless it is a writable folder."""
    allowed = "a writable folder (created if missing)"
    text = str(out_dir)
    if not text.strip():
        raise ParamError(origin, None, "empty folder name", allowed)
    if "\0" in text:
        raise ParamError(origin, None, "folder name contains a NUL byte", allowed)
    shown = text if len(text) <= 80 else text[:77] + "..."
    folder = Path(out_dir)
    try:
        resolved = folder.resolve()
        if any(resolved == d or d in resolved.parents for d in _SYSTEM_DIRS):
            raise ParamError(origin, shown, "is under a system folder", allowed)
        if folder.exists() and not folder.is_dir():
            raise ParamError(origin, shown, "is a file, not a folder", allowed)
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise ParamError(origin, shown, f"cannot write there ({exc.strerror or exc})",
                         allowed) from None
    return folder


def check_study_names(names: list[str]) -> list[str]:
    """``names`` if all are registered studies (and there is one); ParamError otherwise."""
    from arcsec.studies.catalog import unknown_study_message

    if not names or any(not n.strip() for n in names):
        raise ParamError("--studies", None, "empty study name",
                         "comma-separated names from `arcsec list`")
    for n in names:
        if n not in STUDIES:
            raise ParamError("study", n, unknown_study_message(n), "a name from `arcsec list`")
    return names


def checked_options(name: str, options: dict[str, str]) -> dict[str, str]:
    """Executor options (``executor``, ``scheduler``, ``workers``) checked against the study."""
    config = STUDIES[name].Config()
    fields = {f.name for f in dataclasses.fields(config)}
    for option, text in options.items():
        if option not in fields:
            have = [n for n, m in STUDIES.items()
                    if option in {f.name for f in dataclasses.fields(m.Config)}]
            raise ParamError(f"--{option}", None, f"study '{name}' has no sweep executor",
                             "studies with one: " + ", ".join(have))
        apply_sets(config, {option: text}, origin=f"--{option}")
    return dict(options)


def check_config(config) -> None:
    """Checks across settings: folder settings (``*_dir``) writable, a Dask scheduler given."""
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if f.name.endswith("_dir") and isinstance(value, str) and value:
            check_out_dir(value, origin=f"--set {f.name}")
    if getattr(config, "executor", None) == "dask" and not getattr(config, "scheduler", ""):
        raise ParamError("--scheduler", None, "the dask executor needs a scheduler address",
                         "an address such as tcp://host:8786")


def write_outcome(outcome: StudyOutcome, out_dir: Path) -> Path:
    """Write ``<out_dir>/<study>/`` atomically: its tables (CSV), figures (SVG), then
    ``result.json`` (so a new result.json means its tables are in place)."""
    folder = Path(out_dir) / outcome.name
    files = {}
    if outcome.result is not None:
        for key, (_, frame) in outcome.result.tables.items():
            files[f"{key}.csv"] = frame.to_csv(index=False).encode()
        for key, fig in outcome.result.figures.items():
            files[f"{key}.svg"] = figure_svg(fig).encode()
    files["result.json"] = outcome_json(outcome).encode()
    for name, data in files.items():
        atomic_write(folder / name, data)
    return folder / "result.json"
