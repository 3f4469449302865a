"""Which parameter files a run read, and whether they are the seed's own.

A study's seed comparisons mean something only on the seed's own systems. The
SHA-256 of each built-in plant parameter file as transcribed from the seeds is
recorded in ``studies/seed_params.toml``; a run whose files of those kinds all
match is a *seed run*, and only a seed run keeps its seed comparisons (the
runner drops them otherwise, with one note). The calibration file is recorded
but does not decide: it holds our fitted constants, not seed data.
"""

from __future__ import annotations

import functools
import hashlib
import tomllib
from pathlib import Path

from arcsec.plants.registry import param_files_in_use

SEED_DIGESTS_FILE = Path(__file__).resolve().parents[1] / "seed_params.toml"


@functools.lru_cache(maxsize=64)
def _sha256(path: Path, mtime_ns: int, size: int) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def sha256(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes (memoised on its modification time and size)."""
    st = path.stat()
    return _sha256(Path(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=1)
def seed_digests() -> dict[str, str]:
    """Kind -> SHA-256 of the seed's own parameter file of that kind."""
    data = tomllib.loads(SEED_DIGESTS_FILE.read_text())
    return {kind: entry["sha256"] for kind, entry in data["kinds"].items()}


def files_in_use() -> dict[str, dict[str, str]]:
    """Kind -> ``{"path", "sha256"}`` of every parameter file the run reads."""
    return {kind: {"path": str(path), "sha256": sha256(path)}
            for kind, path in sorted(param_files_in_use().items())}


def non_seed_kinds(files: dict[str, dict[str, str]]) -> list[str]:
    """The kinds whose file in use differs from the seed's own (empty: a seed run)."""
    seed = seed_digests()
    return [kind for kind, f in files.items() if kind in seed and f["sha256"] != seed[kind]]
