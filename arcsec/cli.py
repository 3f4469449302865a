"""The ``arcsec`` command: ``list``, ``plant``, ``run`` and ``report``.

Exit status: 0 on success, 1 when a study failed, 2 on bad input (a parameter
file, a key, a value, a study setting, an output folder, a study name), with
one line on standard error naming the input and the allowed form or range, and
no traceback. With ``--json`` the error is also printed on standard output as
``{"error", "file", "key", "allowed"}``. Every input is checked before any
study runs.

``arcsec plant NAME --json`` prints a stable contract::

    {"name": str, "states": [str], "inputs": [str], "outputs": [str],
     "poles": [[re, im], ...],                      # rad/s, sorted
     "modes": [{"freq_hz", "damping", "dominant"}],  # open-loop modes
     "params": {key: {"value", "unit", "source"}}}   # SI values

The keys of ``params`` are the dotted keys ``--set KEY=VALUE`` takes.

The numerical libraries are imported only when a command runs, so ``--help``
and ``--version`` answer at once.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from arcsec import __version__, cache_command
from arcsec.hints import did_you_mean
from arcsec.studies.framework.console import Parser, input_error, key_value_pairs, printable

EXAMPLES = """examples:
  arcsec list
  arcsec plant iog --set 'pointing.look_angle=65 deg'
  arcsec plant sepb --json --set 'mass.m4=1488.1 lb'
  arcsec run iog-look-angle --set bandwidth_hz=1.5 --set look_angles_deg=0,45,90
  arcsec run iog-look-angle --help
  arcsec run payload-sensitivity --workers 2 --set n_per_option=30
  arcsec report --studies plant-checks,gain-functions
"""

#: The ``--set`` example of each command (plants take parameters, studies settings).
PLANT_SET_EXAMPLE = "'pointing.look_angle=65 deg'"
RUN_SET_EXAMPLE = "bandwidth_hz=1.5"


def plant_summary(name: str, params_file: str | None, overrides: dict[str, str]) -> dict:
    """The ``arcsec plant --json`` contract for one plant."""
    import numpy as np

    from arcsec.plants.registry import PLANTS, plant_params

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
    import numpy as np

    s = summary
    lines = [f"{s['name']}: {s['title']}",
             f"  {len(s['states'])} states ({len(s['states']) // 2} coordinates), "
             f"{s['n_free_modes']} free (zero-frequency) modes",
             f"  inputs  ({len(s['inputs'])}): {', '.join(s['inputs'])}",
             f"  outputs ({len(s['outputs'])}): {', '.join(s['outputs'])}",
             "", "  modes            freq (Hz)   damping   dominant body"]
    lines += [f"                 {m['freq_hz']:10.4f}  {m['damping']:8.4f}   {m['dominant']}"
              for m in s["modes"]]
    lines += ["", "  parameters (SI)"]
    width = max(len(k) for k in s["params"])
    for key, p in s["params"].items():
        value = p["value"]
        text = (np.array2string(np.asarray(value), precision=5, separator=", ")
                if isinstance(value, list) else f"{value:.6g}")
        line = f"    {key:<{width}}  {text} {p['unit']}   [{p['source']}]"
        lines.append(line + (f"  -- {p['note']}" if p.get("note") else ""))
    print("\n".join(printable(line) for line in lines))


def _cmd_list(_args) -> int:
    from arcsec.plants.registry import PLANTS
    from arcsec.studies.catalog import TITLES

    print("plants:")
    for entry in PLANTS.values():
        print(f"  {entry.name:<24} {entry.description}")
    print("studies:")
    for name, title in TITLES.items():
        print(f"  {name:<24} {title}")
    return 0


def _cmd_plant(args) -> int:

    from arcsec.plants.params import ParamError
    from arcsec.plants.registry import PLANTS

    if args.params is not None and not args.params.strip():
        raise ParamError("--params", None, "empty file name", "a parameter file (TOML)")
    if args.name not in PLANTS:
        raise ParamError("plant", args.name, "unknown plant" + did_you_mean(args.name, PLANTS),
                         "one of " + ", ".join(PLANTS))
    summary = plant_summary(args.name, args.params,
                            key_value_pairs(args.set, example=PLANT_SET_EXAMPLE))
    if args.json:
        json.dump(summary, sys.stdout, indent=1, sort_keys=True)
        print()
    else:
        _print_plant(summary)
    return 0


def _cmd_run(args) -> int:
    from arcsec.plants.params import ParamError
    from arcsec.studies.framework.runner import run_and_print

    if args.study is None:
        raise ParamError("arcsec run", None, "no study named",
                         "a name from `arcsec run --help`")
    options = {o: str(getattr(args, o)) for o in ("executor", "scheduler", "workers")
               if getattr(args, o) is not None}
    return run_and_print(args.study, key_value_pairs(args.set, example=RUN_SET_EXAMPLE),
                         args.out, args.json, params=args.params, options=options,
                         check_only=args.check)


def _cmd_report(args) -> int:
    if (args.jobs or os.cpu_count() or 1) > 1:  # the workers' imports run beside ours
        from arcsec.studies.framework.fork_server import start_fork_server

        start_fork_server()
    from arcsec.plants.params import ParamError
    from arcsec.reports.render import write_report
    from arcsec.studies.framework.runner import check_out_dir, check_study_names, save_outcome
    from arcsec.studies.framework.schedule import run_studies
    from arcsec.studies.registry import STUDIES

    names = check_study_names(args.studies.split(",")) if args.studies is not None else list(
        STUDIES)
    out = check_out_dir(args.out)

    def saved(outcome) -> None:
        save_outcome(outcome, out)
        verdict = "ok" if outcome.result is not None else f"FAILED: {outcome.error}"
        print(printable(f"  {outcome.name:<28} {verdict}"), flush=True)

    outcomes = run_studies(names, saved, workers=args.jobs)
    try:
        paths = write_report(outcomes, out)
    except OSError as exc:
        raise ParamError("--out", str(out), f"cannot write the report ({exc.strerror or exc})",
                         "a writable folder") from None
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


class _LazyEpilog(Parser):
    """A parser whose epilog is computed when help is shown (it may import the registry)."""

    epilog_fn = None

    def format_help(self) -> str:
        if self.epilog_fn is not None:
            self.epilog = self.epilog_fn()
        return super().format_help()


class _RunHelp(argparse.Action):
    """``run --help`` lists the studies; ``run STUDY --help`` that study's settings."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help=None):  # noqa: A002 - argparse's keyword
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        study = getattr(namespace, "study", None)
        if study is not None:
            parser.epilog_fn = lambda: _study_settings_text(study)
        parser.print_help()
        parser.exit()


def _plants_text() -> str:
    from arcsec.plants.registry import PLANTS

    return "plants:\n" + "\n".join(f"  {e.name:<22} {e.description}" for e in PLANTS.values())


def _studies_text() -> str:
    from arcsec.studies.catalog import TITLES

    return ("studies (`arcsec run STUDY --help` lists a study's settings):\n"
            + "\n".join(f"  {name:<24} {title}" for name, title in TITLES.items()))


def _study_settings_text(study: str) -> str:
    from arcsec.plants.params import ParamError
    from arcsec.studies.framework.console import settings_lines
    from arcsec.studies.framework.runner import check_study_names
    from arcsec.studies.registry import STUDIES

    try:
        check_study_names([study])
    except ParamError as exc:
        return printable(str(exc)) + "\n\n" + _studies_text()
    module = STUDIES[study]
    return (f"{study}: {module.TITLE}\n\nsettings (--set KEY=VALUE):\n"
            + "\n".join(settings_lines(module.Config)))


def _positive_int(text: str) -> int:
    """``--jobs`` value: a whole number of at least 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number >= 1")
    return value


def build_parser(json_errors: bool = False) -> argparse.ArgumentParser:
    """The argument parser (light: it imports no numerical library).

    With ``json_errors`` its usage errors also print the JSON error object.
    """
    parser = Parser(prog="arcsec", description="arcsec: control-design workbench for precision "
                    "pointing (plants, studies, reports)", epilog=EXAMPLES,
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"arcsec {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_LazyEpilog)
    sub.add_parser("list", help="plants and studies, one line each").set_defaults(
        func=_cmd_list)

    def common(p, set_help):
        p.add_argument("--params", metavar="FILE", help="parameter file (TOML) to use")
        p.add_argument("--set", metavar="KEY=VALUE", action="append", help=set_help)
        p.add_argument("--json", action="store_true",
                       help="machine-readable output (errors as a JSON object too)")

    p = sub.add_parser("plant", help="states, signals, poles, modes and parameters of a plant",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.epilog_fn = _plants_text
    p.add_argument("name", metavar="NAME", help="a plant (listed below)")
    common(p, f"override one parameter, e.g. --set {PLANT_SET_EXAMPLE}")
    p.set_defaults(func=_cmd_plant)
    q = sub.add_parser("run", help="run one study and write its JSON and CSV tables",
                       add_help=False, formatter_class=argparse.RawDescriptionHelpFormatter)
    q.epilog_fn = _studies_text
    q.add_argument("-h", "--help", action=_RunHelp,
                   help="show this help (with STUDY: that study's settings) and exit")
    q.add_argument("study", nargs="?", metavar="STUDY", help="a study (listed below)")
    common(q, f"change one study setting, e.g. --set {RUN_SET_EXAMPLE} "
              "(`arcsec run STUDY --help` lists them)")
    q.add_argument("--out", default="out", help="output folder (default: out)")
    q.add_argument("--executor", help="sweep executor of studies that have one: local "
                   "(process pool, default), dask or serial")
    q.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    q.add_argument("--workers", help="number of sweep workers (0: one per core)")
    q.add_argument("--check", action="store_true",
                   help="check every input and exit without running the study")
    q.set_defaults(func=_cmd_run)
    q = sub.add_parser("report", help="run the studies and write out/report.html and .pdf",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    q.epilog_fn = _studies_text
    q.add_argument("--out", default="out", help="output folder (default: out)")
    q.add_argument("--studies", help="comma-separated subset of studies (default: all)")
    q.add_argument("--jobs", type=_positive_int, metavar="N",
                   help="studies run at once, each in its own process (default: one per core)")
    q.set_defaults(func=_cmd_report)
    q = sub.add_parser("calibrate", help="fit the constants the OCR lost (plants/params/"
                       "calibration.toml)")
    q.add_argument("--write", action="store_true", help="write the fit to calibration.toml")
    q.set_defaults(func=_cmd_calibrate)
    from .size_command import register

    register(sub)
    cache_command.add_parser(sub)
    for p in (parser, *sub.choices.values()):
        p.json_errors = json_errors
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    as_json = "--json" in argv
    args = build_parser(as_json).parse_args(argv)
    from arcsec.plants.params import ParamError

    try:
        return args.func(args)
    except BrokenPipeError:  # output piped into `head` and closed early
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the interpreter's flush
        return 0
    except ParamError as exc:
        return input_error(exc, as_json)


if __name__ == "__main__":
    sys.exit(main())
