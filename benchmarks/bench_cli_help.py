"""``arcsec --help``: the light parser against importing what the old CLI loaded before parsing.

arcsec's side runs ``python -m arcsec --help`` in a fresh interpreter. The
baseline is a fresh interpreter that imports the plant and study registries
(numpy, scipy, python-control, pint, pandas, ...), which the CLI did before it
parsed its arguments. The accuracy column says whether ``--help`` loaded any
numerical library (it should not). Times: best of three, same machine, same run.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

from timing import best_of

ROOT = pathlib.Path(__file__).resolve().parents[1]
_ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
_HEAVY = ("numpy", "scipy", "control", "pint", "pandas", "matplotlib")
_HELP_CHECK = ("import sys, contextlib, io\n"
               "from arcsec.cli import main\n"
               "with contextlib.redirect_stdout(io.StringIO()):\n"
               "    try:\n        main(['--help'])\n    except SystemExit:\n        pass\n"
               f"print(sorted(set({_HEAVY!r}) & set(sys.modules)))")


def _python(*args: str) -> str:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, check=True,
                          cwd=ROOT, env=_ENV).stdout


def cases() -> list[dict]:
    ours, _ = best_of(lambda: _python("-m", "arcsec", "--help"))
    base, _ = best_of(lambda: _python("-c", "import arcsec.plants.registry, "
                                            "arcsec.studies.registry"))
    loaded = _python("-c", _HELP_CHECK).strip()
    return [{"benchmark": "cli --help", "case": "python -m arcsec --help",
             "arcsec_s": ours, "baseline": "import both registries", "baseline_s": base,
             "accuracy": "no numerical import" if loaded == "[]" else f"imports {loaded}"}]
