"""Spelling hints for error messages: the nearest valid name to an unknown one."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def did_you_mean(name: str, candidates: Iterable[str], cutoff: float = 0.6) -> str:
    """``"; did you mean 'x'?"`` for the closest candidate to ``name``, or ``""``.

    Parameters
    ----------
    name : str
        The unknown name as given.
    candidates : iterable of str
        The valid names.
    cutoff : float
        Least similarity (0-1, :func:`difflib.get_close_matches`) worth suggesting.

    Returns
    -------
    str
        The hint, ready to append to a message, or an empty string.
    """
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=cutoff)
    return f"; did you mean '{close[0]}'?" if close else ""
