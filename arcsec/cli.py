"""The ``arcsec`` command: ``list``, ``plant``, ``run`` and ``report``.

Exit status: 0 on success, 2 on bad input (a parameter file, a key, a value),
with one line naming the file, the key and the allowed range, and no traceback.

``arcsec plant NAME --json`` prints a stable contract::

    {"name": str, "states": [str], "inputs": [str], "outputs": [str],
     "poles": [[re, im], ...],                      # rad/s, sorted
     "modes": [{"freq_hz", "damping", "dominant"}],  # open-loop modes
     "params": {key: {"value", "unit", "source"}}}   # SI values

The keys of ``params`` are the dotted keys ``--set KEY=VALUE`` takes.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from arcsec.plants.params import ParamError
from arcsec.plants.registry import PLANTS, plant_params


def _overrides(pairs: list[str] | None) -> dict[str, str]:
    out = {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParamError("--set", item, "expected KEY=VALUE, e.g. --set "
                             "suspension_34.K='[125, 125, 125] N/m'")
        out[key.strip()] = value.strip()
    return out


def plant_summary(name: str, params_file: str | None, overrides: dict[str, str]) -> dict:
    """The ``arcsec plant --json`` contract for one plant."""
    params = plant_params(name, params_file, overrides)
    model = PLANTS[name].builder(params)
    A, _, _ = model.state_matrices()
    poles = np.linalg.eigvals(A)
    poles = poles[np.lexsort((poles.imag, poles.real))]
    poles = np.where(np.abs(poles) < 1e-9 * max(1.0, np.max(np.abs(poles))), 0.0, poles)
    modes = model.mode_table()
    return {
        "name": name,
        "title": params.title,
        "states": list(model.states),
        "inputs": list(model.inputs),
        "outputs": list(model.outputs),
        "poles": [[float(p.real), float(p.imag)] for p in poles],
        "modes": [{"freq_hz": float(r.freq_hz), "damping": float(r.damping),
                   "dominant": r.dominant} for r in modes.itertuples()],
        "params": params.to_json(),
        "n_free_modes": model.n_rigid,
    }


def _print_plant(summary: dict) -> None:
    s = summary
    print(f"{s['name']}: {s['title']}")
    print(f"  {len(s['states'])} states ({len(s['states']) // 2} coordinates), "
          f"{s['n_free_modes']} free (zero-frequency) modes")
    print(f"  inputs  ({len(s['inputs'])}): {', '.join(s['inputs'])}")
    print(f"  outputs ({len(s['outputs'])}): {', '.join(s['outputs'])}")
    print("\n  modes            freq (Hz)   damping   dominant body")
    for m in s["modes"]:
        print(f"                 {m['freq_hz']:10.4f}  {m['damping']:8.4f}   {m['dominant']}")
    print("\n  parameters (SI)")
    width = max(len(k) for k in s["params"])
    for key, p in s["params"].items():
        value = p["value"]
        text = (np.array2string(np.asarray(value), precision=5, separator=", ")
                if isinstance(value, list) else f"{value:.6g}")
        line = f"    {key:<{width}}  {text} {p['unit']}   [{p['source']}]"
        print(line + (f"  -- {p['note']}" if p.get("note") else ""))


def _cmd_list(_args) -> int:
    from arcsec.studies.registry import STUDIES

    print("plants:")
    for entry in PLANTS.values():
        print(f"  {entry.name:<24} {entry.description}")
    print("studies:")
    for name, module in STUDIES.items():
        print(f"  {name:<24} {module.TITLE}")
    return 0


def _cmd_plant(args) -> int:
    summary = plant_summary(args.name, args.params, _overrides(args.set))
    if args.json:
        json.dump(summary, sys.stdout, indent=1, sort_keys=True)
        print()
    else:
        _print_plant(summary)
    return 0


def _cmd_run(args) -> int:
    from contextlib import nullcontext

    from arcsec.plants.registry import replacing_params
    from arcsec.studies.framework.runner import run_and_print

    sets = _overrides(args.set)
    for option in ("executor", "scheduler", "workers"):
        if getattr(args, option) is not None:
            sets.setdefault(option, str(getattr(args, option)))
    with replacing_params(args.params) if args.params else nullcontext():
        return run_and_print(args.study, sets, args.out, args.json)


def _cmd_report(args) -> int:
    from arcsec.reports.render import write_report
    from arcsec.studies.framework.runner import run_named, write_outcome
    from arcsec.studies.registry import STUDIES

    names = args.studies.split(",") if args.studies else list(STUDIES)
    outcomes = []
    for name in names:
        outcome = run_named(name, use_cache=True)
        write_outcome(outcome, args.out)
        status = "ok" if outcome.result is not None else f"FAILED: {outcome.error}"
        print(f"  {name:<28} {status}")
        outcomes.append(outcome)
    paths = write_report(outcomes, args.out)
    print(f"wrote {paths['html']} and {paths['pdf']}")
    return 0


def _cmd_calibrate(args) -> int:
    from arcsec.studies.ips.calibration import Config, fit, write_calibration_file

    sa, _, _ = fit(Config())
    print(f"fitted: gyro {sa.gyro_hz:.4g} Hz, torquer {sa.torquer_hz:.4g} Hz, "
          f"CMG {sa.cmg_hz:.4g} Hz, crew force {sa.crew_amplitude_n:.5g} N")
    if args.write:
        print("wrote", write_calibration_file(sa))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="arcsec", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="plants and studies, one line each").set_defaults(
        func=_cmd_list)

    def common(p):
        p.add_argument("--params", metavar="FILE", help="parameter file (TOML) to use")
        p.add_argument("--set", metavar="KEY=VALUE", action="append",
                       help="override one parameter, e.g. --set 'pointing.look_angle=65 deg'")
        p.add_argument("--json", action="store_true", help="machine-readable output")

    p = sub.add_parser("plant", help="states, signals, poles, modes and parameters of a plant")
    p.add_argument("name", choices=sorted(PLANTS), metavar="NAME",
                   help="one of: " + ", ".join(PLANTS))
    common(p)
    p.set_defaults(func=_cmd_plant)
    q = sub.add_parser("run", help="run one study and write its JSON and CSV tables")
    q.add_argument("study")
    common(q)
    q.add_argument("--out", default="out", help="output folder (default: out)")
    q.add_argument("--executor", choices=("local", "dask", "serial"),
                   help="sweep executor of studies that have one (default: local pool)")
    q.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    q.add_argument("--workers", type=int, help="number of sweep workers")
    q.set_defaults(func=_cmd_run)
    q = sub.add_parser("report", help="run the studies and write out/report.html and .pdf")
    q.add_argument("--out", default="out", help="output folder (default: out)")
    q.add_argument("--studies", help="comma-separated subset of studies")
    q.set_defaults(func=_cmd_report)
    q = sub.add_parser("calibrate", help="fit the constants the OCR lost (plants/params/"
                       "calibration.toml)")
    q.add_argument("--write", action="store_true", help="write the fit to calibration.toml")
    q.set_defaults(func=_cmd_calibrate)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except BrokenPipeError:  # output piped into `head` and closed early
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the interpreter's flush
        return 0
    except (ParamError, KeyError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
        print(f"arcsec: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
