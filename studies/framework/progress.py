"""Progress bars for study sweeps (tqdm on standard error; silent when not a terminal)."""

from __future__ import annotations

from tqdm import tqdm


def progress(items, what: str):
    """Iterate ``items`` with a progress bar labelled ``what``."""
    return tqdm(items, desc=what, leave=False, disable=None)
