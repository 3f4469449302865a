"""On-disk cache of study results, keyed by study, config, parameter files and code.

The key is a SHA-256 over the study name, its config (JSON), the bytes of every
parameter file under ``plants/params`` and the source of the ``plants``,
``design`` and ``studies`` packages, so any change to inputs or code misses the
cache. Entries are pickled :class:`~studies.base.StudyResult` objects under
``$ARCSEC_CACHE_DIR`` (default ``.arcsec-cache`` in the working directory),
written atomically. Failed studies are never cached.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import pickle
from pathlib import Path

from arcsec.studies.framework.base import StudyResult

_ROOT = Path(__file__).resolve().parents[2]


def cache_dir() -> Path:
    return Path(os.environ.get("ARCSEC_CACHE_DIR", ".arcsec-cache"))


@functools.lru_cache(maxsize=1)
def code_and_params_digest() -> str:
    """Digest of the parameter files and of the plants, design and studies sources."""
    h = hashlib.sha256()
    files = sorted((_ROOT / "plants" / "params").glob("*.toml"))
    for pkg in ("plants", "design", "studies"):
        files += sorted((_ROOT / pkg).rglob("*.py"))
    for f in files:
        h.update(str(f.relative_to(_ROOT)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def cache_key(name: str, config: dict) -> str:
    """Key of one study run; includes any ``--params`` replacement file's bytes."""
    from arcsec.plants.registry import replacement_files

    extra = {kind: hashlib.sha256(path.read_bytes()).hexdigest()
             for kind, path in sorted(replacement_files().items())}
    payload = json.dumps({"study": name, "config": config, "params": extra}, sort_keys=True,
                         default=str)
    return hashlib.sha256((payload + code_and_params_digest()).encode()).hexdigest()[:32]


def load(key: str) -> StudyResult | None:
    path = cache_dir() / f"{key}.pkl"
    if not path.exists():
        return None
    try:
        return pickle.loads(path.read_bytes())
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError):
        return None


def store(key: str, result: StudyResult) -> None:
    from arcsec.studies.framework.io import atomic_write

    atomic_write(cache_dir() / f"{key}.pkl", pickle.dumps(result))
