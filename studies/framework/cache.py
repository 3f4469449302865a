"""On-disk cache of study results that holds data, never code.

Key: a SHA-256 over the entry schema version, the study name, its config
(JSON), the bytes of every built-in parameter file and of every ``--params``
replacement file, the sources of the ``plants``, ``design`` and ``studies``
packages and the versions of the numerical libraries (:data:`LIBRARIES`), so
a change to any input, to the code or to a library misses the cache.

Entry: the folder ``<cache>/results/<key>/`` holding the files a run writes
anyway, in formats that are parsed, never executed:

* ``entry.json``: schema version, key, the result's fields (every field but
  tables and figures as data: config, notes, seed comparisons...; table
  captions, figure names) and the SHA-256 of every other file, plus a SHA-256
  of its own body;
* ``table-<name>.nc``: each table, typed and columnar (:mod:`arcsec.studies.framework.table_codec`);
* ``figure-<n>.svg`` and ``figure-<n>.png``: each figure's SVG text and the raster
  copy the PDF embeds (:func:`arcsec.studies.framework.figures.figure_png`).

The entry is rebuilt into a :class:`~arcsec.studies.framework.base.StudyResult` whose figures
are :class:`~arcsec.studies.framework.figures.StoredFigure` (SVG text with the PNG
beside; :func:`arcsec.studies.framework.figures.figure_svg` accepts either). An entry
that fails to parse, has another schema version or a digest mismatch is
discarded with one warning line and the study recomputed. A cache folder
that cannot be read or written is skipped with one warning: the study's
own outputs are still written.

Entries are written into a temporary folder and renamed into place, so a
reader sees a complete entry or none; of two concurrent writers of one key
the first rename wins and the other discards its copy (the contents are
identical). Failed studies are never cached.

Folder: ``$ARCSEC_CACHE_DIR`` when set (an empty value is an error, never the
working directory), else the per-user cache folder (``platformdirs``, e.g.
``~/.cache/arcsec`` on Linux).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.metadata
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

from arcsec.plants.params import ParamError
from arcsec.studies.framework.base import SeedComparison, StudyResult
from arcsec.studies.framework.figures import StoredFigure
from arcsec.studies.framework.io import atomic_write, remove_dead_temporaries, temp_prefix
from arcsec.studies.framework.notices import warn

_ROOT = Path(__file__).resolve().parents[2]
#: Version of the entry layout; an entry of another version is discarded.
SCHEMA = 4
#: Libraries whose version enters every key: an upgrade can change the numbers.
LIBRARIES = ("numpy", "scipy", "control", "casadi", "cvxpy")
ENV = "ARCSEC_CACHE_DIR"


def cache_dir() -> Path:
    """The cache folder: ``$ARCSEC_CACHE_DIR``, or the per-user cache folder.

    Raises :class:`~arcsec.plants.params.ParamError` for an empty ``ARCSEC_CACHE_DIR``.
    """
    value = os.environ.get(ENV)
    if value is None:
        import platformdirs

        return Path(platformdirs.user_cache_dir("arcsec", appauthor=False))
    if not value.strip():
        raise ParamError(ENV, None, "is empty",
                         "a folder path; unset it to use the per-user cache folder")
    return Path(value)


def results_dir() -> Path:
    """Where the cached study results are (one folder per key)."""
    return cache_dir() / "results"


@functools.lru_cache(maxsize=1)
def code_and_params_digest() -> str:
    """Digest of the built-in parameter files, the plants, design and studies sources and
    the versions of :data:`LIBRARIES`."""
    h = hashlib.sha256()
    files = sorted((_ROOT / "plants" / "params").glob("*.toml"))
    for pkg in ("plants", "design", "studies"):
        files += sorted((_ROOT / pkg).rglob("*.py"))
    for f in files:
        h.update(str(f.relative_to(_ROOT)).encode())
        h.update(f.read_bytes())
    for lib in LIBRARIES:
        try:
            version = importlib.metadata.version(lib)
        except importlib.metadata.PackageNotFoundError:
            version = "not installed"
        h.update(f"\n{lib}=={version}".encode())
    return h.hexdigest()


def inputs_digest() -> str:
    """:func:`code_and_params_digest` plus the bytes of the ``--params`` replacement files
    in force: everything besides a study's config that its numbers depend on."""
    from arcsec.plants.registry import replacement_files

    extra = {kind: hashlib.sha256(path.read_bytes()).hexdigest()
             for kind, path in sorted(replacement_files().items())}
    return hashlib.sha256((json.dumps(extra, sort_keys=True)
                           + code_and_params_digest()).encode()).hexdigest()


def cache_key(name: str, config: dict) -> str:
    """Key of one study run (see the module docstring for what it covers)."""
    payload = json.dumps({"schema": SCHEMA, "study": name, "config": config}, sort_keys=True,
                         default=str)
    return hashlib.sha256((payload + inputs_digest()).encode()).hexdigest()[:32]


# --- values in entry.json: tuples and non-finite floats survive the round trip ----------

def _tagged(value):
    if isinstance(value, tuple):
        return {"$tuple": [_tagged(v) for v in value]}
    if isinstance(value, list):
        return [_tagged(v) for v in value]
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise TypeError("a dict with non-string keys")
        return {k: _tagged(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return {"$float": repr(value)}
    if hasattr(value, "item") and not isinstance(value, str | bytes):  # numpy scalar
        return _tagged(value.item())
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise TypeError(f"a value of type {type(value).__name__}")


def _untagged(value):
    if isinstance(value, list):
        return [_untagged(v) for v in value]
    if isinstance(value, dict):
        if set(value) == {"$tuple"}:
            return tuple(_untagged(v) for v in value["$tuple"])
        if set(value) == {"$float"}:
            return float(value["$float"])
        return {k: _untagged(v) for k, v in value.items()}
    return value


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _canonical(body: dict) -> bytes:
    return json.dumps(body, sort_keys=True, allow_nan=False).encode()


#: StudyResult fields stored as files or rebuilt objects; the others go into entry.json as
#: they are (JSON data: text, numbers, lists, tuples, dicts).
_STRUCTURED = ("tables", "figures", "comparisons")


def encode_entry(key: str, result: StudyResult) -> dict[str, bytes]:
    """The files of the cache entry of ``result`` (file name -> bytes)."""
    from arcsec.studies.framework.figures import caption_parts, figure_png, figure_svg
    from arcsec.studies.framework.table_codec import encode_table

    files = {}
    for _, frame in result.tables.values():
        files[f"table-{len(files)}.nc"] = encode_table(frame)
    tables = dict(zip(result.tables, files, strict=True))
    figures = {}
    for name, fig in result.figures.items():
        figures[name] = f"figure-{len(figures)}"
        files[f"{figures[name]}.svg"] = figure_svg(fig).encode()
        png = figure_png(fig)
        if png is not None:
            files[f"{figures[name]}.png"] = png
    scalars = {f.name: getattr(result, f.name) for f in dataclasses.fields(StudyResult)
               if f.name not in _STRUCTURED}
    body = _tagged({
        "schema": SCHEMA, "key": key, "result": scalars,
        "comparisons": [dataclasses.asdict(c) for c in result.comparisons],
        "tables": [[name, caption, tables[name]]
                   for name, (caption, _) in result.tables.items()],
        "figures": [[name, stem, list(caption_parts(result.figures[name]))]
                    for name, stem in figures.items()],
        # JSON objects are stored with sorted keys: the order of each dict field's keys
        # (a study's settings in their Config order), so a hit equals the fresh result
        "key_order": {name: list(value) for name, value in scalars.items()
                      if isinstance(value, dict)},
        "files": {name: _sha(data) for name, data in files.items()},
    })
    files["entry.json"] = json.dumps({"sha256": _sha(_canonical(body)), "body": body},
                                     sort_keys=True, indent=1).encode()
    return files


def decode_entry(key: str, folder: Path) -> StudyResult:
    """The result stored in the entry ``folder``; ValueError (or another parse error)
    when the entry is damaged, of another schema version or of another key."""
    from arcsec.studies.framework.table_codec import decode_table

    doc = json.loads((folder / "entry.json").read_bytes())
    body = doc["body"]
    if _sha(_canonical(body)) != doc["sha256"]:
        raise ValueError("entry.json digest mismatch")
    if body["schema"] != SCHEMA:
        raise ValueError(f"schema version {body['schema']}, expected {SCHEMA}")
    if body["key"] != key:
        raise ValueError("entry of another key")
    data = {}
    for name, digest in body["files"].items():
        if "/" in name or name.startswith("."):
            raise ValueError(f"bad file name {name!r}")
        data[name] = (folder / name).read_bytes()
        if _sha(data[name]) != digest:
            raise ValueError(f"{name}: digest mismatch")
    body = _untagged(body)
    scalars = body["result"]
    for name, keys in body["key_order"].items():
        scalars[name] = {k: scalars[name][k] for k in keys}
    result = StudyResult(**scalars)
    result.comparisons = [SeedComparison(**c) for c in body["comparisons"]]
    for name, caption, file in body["tables"]:
        result.add_table(name, caption, decode_table(data[file]))
    for name, stem, parts in body["figures"]:
        result.figures[name] = StoredFigure(data[f"{stem}.svg"].decode(), tuple(parts),
                                            data.get(f"{stem}.png"))
    return result


def load(key: str) -> StudyResult | None:
    """The cached result of ``key``, or None (a miss, an unreadable cache or a damaged
    entry, which is removed; the last two with one warning line)."""
    folder = results_dir() / key
    try:
        if not (folder / "entry.json").exists():
            return None
    except OSError as exc:
        warn(f"cannot read the cache folder {folder.parent}: {exc}; not using the cache")
        return None
    try:
        result = decode_entry(key, folder)
    except PermissionError as exc:
        warn(f"cannot read cache entry {folder}: {exc}; recomputing")
        return None
    except Exception as exc:  # noqa: BLE001 - any damage of the data means: recompute
        warn(f"discarding damaged cache entry {folder} ({type(exc).__name__}: {exc}); "
             "recomputing")
        _discard(folder)
        return None
    try:
        remove_dead_temporaries(folder.parent, folder.name)  # copies of killed writers
    except OSError:
        pass
    return result


def _discard(folder: Path) -> None:
    """Remove an entry folder: renamed aside first, so readers never see half of it."""
    aside = folder.with_name(f"{temp_prefix(folder)}discard.tmp")
    try:
        os.rename(folder, aside)
    except OSError:
        return
    shutil.rmtree(aside, ignore_errors=True)


def store(key: str, result: StudyResult) -> None:
    """Cache ``result`` under ``key``; on any failure warn once and go on uncached."""
    folder = results_dir() / key
    tmp = None
    try:
        files = encode_entry(key, result)
        folder.parent.mkdir(parents=True, exist_ok=True)
        remove_dead_temporaries(folder.parent, folder.name)
        tmp = Path(tempfile.mkdtemp(dir=folder.parent, prefix=temp_prefix(folder),
                                    suffix=".tmp"))
        for name, data in files.items():
            (tmp / name).write_bytes(data)
        os.chmod(tmp, 0o755)
        try:
            os.rename(tmp, folder)
            tmp = None
        except OSError:
            if not (folder / "entry.json").exists():
                raise
            # a concurrent run stored this key first: its entry has the same content
    except Exception as exc:  # noqa: BLE001 - a cache that cannot be written is skipped
        warn(f"cannot write cache entry {folder} ({type(exc).__name__}: {exc}); "
             "result not cached")
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def reports_dir() -> Path:
    """Where rendered report PDFs are kept (:func:`reports.render.write_report`)."""
    return cache_dir() / "reports"


def _timing_file(name: str) -> Path:
    return cache_dir() / "timings" / f"{name}.txt"


def record_seconds(name: str, seconds: float) -> None:
    """Keep how long study ``name`` took to compute (s), a scheduling hint only: it never
    enters a result or a key (:func:`last_seconds`). A cache that cannot be written is
    skipped silently (the result store warns already)."""
    try:
        atomic_write(_timing_file(name), f"{seconds:.3f}\n".encode())
    except OSError:
        pass


def last_seconds(name: str) -> float | None:
    """How long study ``name`` took when it was last computed here (s), or None."""
    try:
        return float(_timing_file(name).read_text())
    except (OSError, ValueError):
        return None


def info() -> dict:
    """The cache folder, its number of result entries and sweep stores, and its size (bytes)."""
    root = cache_dir()
    entries = (sorted(p for p in (root / "results").iterdir() if not p.name.startswith("."))
               if (root / "results").is_dir() else [])
    sweeps = (sorted(p for p in (root / "sweeps").iterdir() if not p.name.startswith("."))
              if (root / "sweeps").is_dir() else [])
    size = sum(f.stat().st_size for f in root.rglob("*") if f.is_file()) if root.is_dir() else 0
    return {"folder": str(root), "results": len(entries), "sweeps": len(sweeps), "bytes": size}


def clear() -> int:
    """Delete the cached results and sweep stores (and the study timings and rendered PDFs
    kept beside them); the number of result entries and sweep stores removed."""
    root = cache_dir()
    removed = 0
    for sub in ("timings", "reports"):  # hints and renderings, not counted as entries
        shutil.rmtree(root / sub, ignore_errors=True)
    for sub in ("results", "sweeps"):
        if (root / sub).is_dir():
            for p in (root / sub).iterdir():
                shutil.rmtree(p) if p.is_dir() else p.unlink()
                removed += not p.name.startswith(".")
    return removed
