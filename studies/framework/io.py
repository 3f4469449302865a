"""Atomic file output: nothing is ever half-written; a file is either its old complete
content or its new one.

:func:`atomic_write` writes to a temporary file in the same folder, flushes it
to disk and renames it over the target. The temporary file is named
``.<name>.<pid>.<random>.tmp``, so a writer killed before its rename (even
by SIGKILL) leaves only a hidden file that carries its process id; the next
write of the same target removes the temporaries of writers no longer alive
and leaves those of live (concurrent) writers alone. A target that already
holds exactly the new bytes is not rewritten, so concurrent runs writing the
same result leave one intact, identical file.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path


def process_alive(pid: int) -> bool:
    """Whether process ``pid`` exists (a process of another user counts as alive)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def temp_prefix(path: Path) -> str:
    """The name prefix of this process's temporaries for ``path``."""
    return f".{path.name}.{os.getpid()}."


_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.[^.]+\.tmp$")


def remove_dead_temporaries(folder: Path, name: str | None = None) -> None:
    """Delete the temporary files or folders in ``folder`` (of target ``name``, or of any
    target) left by writers that have died."""
    for tmp in Path(folder).glob(".*.tmp"):
        match = _TEMPORARY.match(tmp.name)
        if match and name in (None, match["name"]) and not process_alive(int(match["pid"])):
            if tmp.is_dir():
                shutil.rmtree(tmp, ignore_errors=True)
            else:
                tmp.unlink(missing_ok=True)


def _same_content(path: Path, data: bytes) -> bool:
    try:
        return path.stat().st_size == len(data) and path.read_bytes() == data
    except OSError:
        return False


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if _same_content(path, data):
        remove_dead_temporaries(path.parent, path.name)
        return
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=temp_prefix(path), suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    remove_dead_temporaries(path.parent, path.name)
