"""``arcsec size OPTION`` (the least bandwidth and interface stiffness) and ``arcsec params NAME``.

``arcsec size`` sizes one IPS option (:mod:`studies.ips_sizing`,
:func:`design.sizing.size`) on the built-in parameter files or the user's
(``--params``, once per kind: the option's plant kind and ``calibration``;
another kind is refused with exit status 2), with ``--set KEY=VALUE`` on
either, and prints the answer, the margins there, the binding constraints,
the independent re-check and the sensitivities (``--json``: the full record,
with the parameter files used and their SHA-256). ``arcsec params NAME``
writes a commented template of a plant's parameter file.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import tempfile
from pathlib import Path


def _quantity(text: str, unit: str, what: str) -> float:
    from arcsec.plants.params import ParamError
    from arcsec.plants.units import ureg

    try:
        return float(ureg.Quantity(text).to(unit).magnitude)
    except Exception as exc:  # pint raises several types for bad text or units
        raise ParamError(what, None, f"cannot read {text!r} as a quantity in {unit} ({exc})"
                         ) from None


def _split_sets(pairs, plant: str) -> tuple[dict, dict]:
    """``--set`` pairs split into plant and calibration overrides (by the schema of the key)."""
    from arcsec.plants.params import ParamError
    from arcsec.plants.registry import SCHEMAS, kind_of

    plant_schema, cal_schema = SCHEMAS[kind_of(plant)], SCHEMAS[kind_of("calibration")]
    plant_ov, cal_ov = {}, {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParamError("--set", item, "expected KEY=VALUE, e.g. --set 'inertia.J6=[2500, "
                             "2200, 2800] kg*m^2'")
        if key in plant_schema:
            plant_ov[key] = value.strip()
        elif key in cal_schema:
            cal_ov[key] = value.strip()
        else:
            import difflib

            close = difflib.get_close_matches(key, [*plant_schema, *cal_schema], n=1)
            raise ParamError("--set", key, "unknown key" + (f"; did you mean '{close[0]}'?"
                                                            if close else ""),
                             f"keys of the '{plant}' or 'calibration' parameter files")
    return plant_ov, cal_ov


def _files_used(plant: str) -> list[dict]:
    from arcsec.plants.registry import PLANTS, SHARED_PARAMS, kind_of, replacement_files

    replaced = replacement_files()
    out = []
    for name, default in ((plant, PLANTS[plant].params_file),
                          ("calibration", SHARED_PARAMS["calibration"])):
        path = Path(replaced.get(kind_of(name), default))
        out.append({"kind": kind_of(name), "path": str(path),
                    "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
                    "built_in": path == default})
    return out


def _fmt(x: float, spec: str = ".4g") -> str:
    return format(x, spec) if math.isfinite(x) else str(x)


def _print(record: dict) -> None:
    d, r = record["design_point"], record
    print(f"{d['label']}")
    for f in record["parameter_files"]:
        print(f"  parameters: {f['path']} ({f['kind']}{', built-in' if f['built_in'] else ''})")
    print(f"  requirement: {r['requirement']} line-of-sight error under crew motion "
          f"(B = {d['crew_amplitude_n']:.4g} N)")
    if not r["feasible"]:
        print(f"  NOT ACHIEVABLE: {r['infeasible_reason']}")
        return
    print(f"  sized loop bandwidth: {r['bandwidth_hz']:.4g} Hz   (binding: "
          f"{r['bandwidth_binding']})")
    if "interface_hz" in r:
        k = ", ".join(f"{x:.4g}" for x in r["interface_stiffness_Nm_per_rad"])
        print(f"  sized interface {d['sized_interface']}: {r['interface_hz']:.4g} Hz, "
              f"k = [{k}] N*m/rad (x, y, z)   (binding: {r['stiffness_binding']})")
    print(f"  error at the design: {r['error_arcsec']:.4g} arcsec")
    m = r["margins"]
    if m:
        print(f"  margins (worst of {len(m['loop_breaks'])} loop breaks): gain "
              f"{_fmt(m['gain_margin_db'], '.3g')} dB, phase {_fmt(m['phase_margin_deg'], '.3g')}"
              f" deg, disk {m['disk_margin']:.3g}")
    v = r["verification"]
    if v:
        print(f"  re-check (python-control feedback, poles, forced_response): "
              f"{'confirmed' if v['confirmed'] else 'NOT confirmed'}: {v['note']}")
        for p in v["points"]:
            why = (p["margin_failed"] or ("requirement" if not p["meets_requirement"] else "")
                   or ("stability" if not p["stable"] else ""))
            print(f"    {p['label']:<22} {p['bandwidth_hz']:.4g} Hz, p = "
                  f"{p['stiffness_factor']:.4g}: error {_fmt(p['error_arcsec'])} arcsec, "
                  f"{'fails ' + why if p['fails'] else 'meets every constraint'}")
    if r["sensitivities"]:
        print("  sensitivities d log(answer) / d log(parameter):")
        print(f"    {'parameter':<24} {'bandwidth':>10} {'stiffness':>10}")
        for name, s in r["sensitivities"].items():
            print(f"    {name:<24} {s['bandwidth']:>10.3g} "
                  f"{_fmt(s.get('stiffness', math.nan), '.3g'):>10}")
    print(f"  method: {r['method']}")


def _cmd_size(args) -> int:
    from arcsec.design.sizing import MarginFloors
    from arcsec.plants.ips.sizing import (
        OPTIONS,
        SENSITIVITY_NAMES,
        size_option,
        sized_record,
        sizing_for,
    )
    from arcsec.plants.registry import kind_of, replacing_each

    if args.option not in OPTIONS:
        from arcsec.hints import did_you_mean
        from arcsec.plants.params import ParamError

        raise ParamError("arcsec size", "OPTION", f"unknown option '{args.option}'"
                         + did_you_mean(args.option, OPTIONS), ", ".join(OPTIONS))
    option = OPTIONS[args.option]
    expected = (kind_of(option.plant), kind_of("calibration"))
    requirement = _quantity(args.requirement, "arcsec", "--requirement")
    window = _quantity(args.window, "s", "--window")
    floors = MarginFloors(args.gain_margin_db, args.phase_margin_deg, args.disk_margin)
    with replacing_each(args.params, expected):
        plant_ov, cal_ov = _split_sets(args.set, option.plant)
        sizing = sizing_for(args.option, plant_ov, cal_ov, requirement, args.metric, window,
                            floors)
        result = size_option(sizing, () if args.no_sensitivities else SENSITIVITY_NAMES)
        record = {"parameter_files": _files_used(option.plant),
                  "settings": {"set": dict(plant_ov) | dict(cal_ov)},
                  **sized_record(sizing, result)}
    if args.json:
        json.dump(record, sys.stdout, indent=1, sort_keys=True)
        print()
    else:
        _print(record)
    return 0


def _cmd_params(args) -> int:
    from arcsec.plants.params_template import template
    from arcsec.plants.registry import PLANTS, SHARED_PARAMS

    if args.name not in PLANTS and args.name not in SHARED_PARAMS:
        from arcsec.hints import did_you_mean
        from arcsec.plants.params import ParamError

        names = [*PLANTS, *SHARED_PARAMS]
        raise ParamError("arcsec params", "NAME", f"unknown parameter set '{args.name}'"
                         + did_you_mean(args.name, names), ", ".join(names))
    text = template(args.name)
    if args.out is None:
        sys.stdout.write(text)
        return 0
    out = Path(args.out)
    fd, tmp = tempfile.mkstemp(dir=out.parent if str(out.parent) else ".", suffix=".tmp")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, out)
    print(f"wrote {out}")
    return 0


def _options_text() -> str:
    from arcsec.plants.ips.sizing import OPTIONS

    return "options:\n" + "\n".join(f"  {k:<16} {o.label}" for k, o in OPTIONS.items())


def _params_names_text() -> str:
    from arcsec.plants.registry import PLANTS, SHARED_PARAMS

    return ("parameter sets:\n" + "\n".join(f"  {e.name:<22} {e.description}"
                                             for e in PLANTS.values())
            + "".join(f"\n  {name:<22} shared parameter set" for name in SHARED_PARAMS))


def register(sub) -> None:
    """Add ``size`` and ``params`` to the ``arcsec`` subcommands (nothing heavy imported)."""
    import argparse

    p = sub.add_parser("size", help="least loop bandwidth and interface stiffness for the "
                       "pointing requirement, with margins",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.epilog_fn = _options_text
    p.add_argument("option", metavar="OPTION", help="an IPS option (listed below)")
    p.add_argument("--params", metavar="FILE", action="append",
                   help="parameter file (TOML); once per kind (the option's plant, calibration)")
    p.add_argument("--set", metavar="KEY=VALUE", action="append",
                   help="override a plant or calibration parameter, e.g. "
                   "--set 'crew.amplitude=250 N'")
    p.add_argument("--requirement", default="1 arcsec", help="pointing requirement "
                   "(default '1 arcsec')")
    p.add_argument("--metric", choices=("peak", "rpe"), default="peak",
                   help="peak error or windowed RPE (default peak)")
    p.add_argument("--window", default="10 s", help="RPE window (default '10 s')")
    p.add_argument("--gain-margin-db", type=float, default=6.0, help="floor (default 6 dB)")
    p.add_argument("--phase-margin-deg", type=float, default=30.0,
                   help="floor (default 30 deg)")
    p.add_argument("--disk-margin", type=float, default=0.5,
                   help="balanced disk margin floor (default 0.5)")
    p.add_argument("--no-sensitivities", action="store_true", help="skip the sensitivities")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_cmd_size)
    q = sub.add_parser("params", help="write a commented template of a plant's parameter file",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    q.epilog_fn = _params_names_text
    q.add_argument("name", metavar="NAME", help="a plant or shared parameter set (listed below)")
    q.add_argument("--out", "-o", metavar="FILE", help="write to FILE (default: stdout)")
    q.set_defaults(func=_cmd_params)
