"""Run every ``benchmarks/bench_*.py`` and print one table.

Each benchmark module exposes ``cases() -> list[dict]``; a row has the keys
``benchmark``, ``case``, ``arcsec_s`` (our wall time, s), ``baseline`` (what we
compare against), ``baseline_s`` (its wall time, s, or NaN when it fails),
``accuracy`` (a short string) and optionally ``note``. The speed-up column is
``baseline_s / arcsec_s`` measured in the same process, never an absolute time.

A row may also carry ``eig_ratio``: its cost as a multiple of one
``numpy.linalg.eigvals`` of the same closed loop, timed in the same process
(``eig_s`` is that floor, s, timed over stretches as long as the operation and
in alternation with it, :func:`timing.ratio_to_floor`), and ``target`` (the
ratio aimed at). These are printed as a second table. Everything is also
written to ``out/bench.json`` (rows, the machine's load average and the thread
settings), so ratios can be compared across commits.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import pathlib
import platform
import sys


def _load(path: pathlib.Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _fmt_time(t: float) -> str:
    failed = t is None or (isinstance(t, float) and math.isnan(t))
    return "fails" if failed else f"{t * 1e3:9.2f} ms"


def main(argv: list[str] | None = None) -> int:
    here = pathlib.Path(__file__).parent
    sys.path.insert(0, str(here))  # the benchmark modules share benchmarks/timing.py
    rows = []
    for path in sorted(here.glob("bench_*.py")):
        rows.extend(_load(path).cases())
    header = (f"{'benchmark':<22} {'case':<34} {'arcsec':>12} {'baseline':<26} "
              f"{'base time':>12} {'speed-up':>9}  accuracy")
    print(header)
    print("-" * len(header))
    for r in rows:
        base = r.get("baseline_s", float("nan"))
        ratio = "-" if base is None or math.isnan(base) else f"{base / r['arcsec_s']:8.1f}x"
        print(f"{r['benchmark']:<22} {r['case']:<34} {_fmt_time(r['arcsec_s']):>12} "
              f"{r['baseline']:<26} {_fmt_time(base):>12} {ratio:>9}  {r['accuracy']}")
        if r.get("note"):
            print(f"{'':<22} note: {r['note']}")
    ratios = [r for r in rows if "eig_ratio" in r]
    if ratios:
        print()
        head = f"{'cost in eigvals of the same closed loop':<58} {'ratio':>8} {'target':>8}  floor"
        print(head)
        print("-" * len(head))
        for r in ratios:
            target = f"<= {r['target']:g}x" if r.get("target") else "-"
            print(f"{r['benchmark'] + ': ' + r['case']:<58} {r['eig_ratio']:7.2f}x {target:>8}  "
                  f"{r['eig_s'] * 1e3:.2f} ms")
    out = here.parent / "out"
    out.mkdir(exist_ok=True)
    meta = {"load_average": list(os.getloadavg()), "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "threads": {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}}
    (out / "bench.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1,
                                               default=float) + "\n")
    print(f"\nwrote {out / 'bench.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
