"""``arcsec cache info|clear``: show or empty the result cache.

The cache is :mod:`arcsec.studies.framework.cache`.

``info`` prints the cache folder, its number of cached study results and sweep
stores and its size; with ``--json`` the same as one JSON object
(``folder``, ``results``, ``sweeps``, ``bytes``). ``clear`` deletes the cached
results and sweep stores and says how many it removed.
"""

from __future__ import annotations

import json
import sys


def _run(args) -> int:
    from arcsec.studies.framework import cache

    if args.action == "info":
        info = cache.info()
        if args.json:
            json.dump(info, sys.stdout, sort_keys=True)
            print()
        else:
            print(f"cache folder: {info['folder']}")
            print(f"  {info['results']} study results, {info['sweeps']} sweep stores, "
                  f"{info['bytes'] / 1e6:.1f} MB")
        return 0
    removed = cache.clear()
    print(f"removed {removed} entries from {cache.cache_dir()}")
    return 0


def add_parser(subparsers) -> None:
    """Register ``arcsec cache`` on the CLI's subparsers."""
    p = subparsers.add_parser("cache", help="show (info) or empty (clear) the result cache; "
                              "the folder is $ARCSEC_CACHE_DIR or the per-user cache folder")
    p.add_argument("action", choices=("info", "clear"))
    p.add_argument("--json", action="store_true", help="machine-readable output (info)")
    p.set_defaults(func=_run)
