"""One-line warnings on stderr: ``arcsec: warning: ...``.

Used where arcsec goes on despite a problem (a damaged cache entry, a cache
folder that cannot be written). Control characters are replaced, so a path
or an error text cannot move the terminal's cursor or change its colours;
a message already given in this process is not repeated.
"""

from __future__ import annotations

import re
import sys

_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f]")
_GIVEN: set[str] = set()


def warn(message: str) -> None:
    """Print ``arcsec: warning: message`` on one line of stderr (once per process)."""
    line = _CONTROL.sub("?", f"arcsec: warning: {message}")
    if line not in _GIVEN:
        _GIVEN.add(line)
        print(line, file=sys.stderr, flush=True)
