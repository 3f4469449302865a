"""A commented template of a plant's parameter file, to start a user's own system from.

``template(name)`` reads the built-in file of a registered plant (or a shared
set such as ``calibration``) and writes it back with, above each entry, a
comment naming what the key is, the units it accepts and its allowed range
(from the schema). Every entry keeps its value, unit, source, note and
correction fields, so the template loads as it is and gives the same plant.
"""

from __future__ import annotations

import json
import tomllib

from arcsec.plants.registry import PLANTS, SCHEMAS, SHARED_PARAMS, get_entry


def _value(v) -> str:
    """A TOML inline value: text, a number, a boolean or a list of numbers."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(v)


def template(name: str) -> str:
    """The commented TOML template of plant (or shared parameter set) ``name``.

    Parameters
    ----------
    name : str
        A registered plant or shared parameter set.

    Returns
    -------
    str
        The template: the built-in file's entries, each under a comment with its meaning,
        units and allowed range; it loads to the same parameters.
    """
    path = SHARED_PARAMS[name] if name in SHARED_PARAMS else get_entry(name).params_file
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    meta = raw.pop("meta")
    schema = SCHEMAS[meta["kind"]]
    users = [p for p, e in PLANTS.items() if e.params_file == path] or [name]
    lines = [f"# Parameter file of kind '{meta['kind']}' ({meta.get('title', '')}).",
             f"# Template written by `arcsec params {name}` from {path.name}; used by the "
             f"plants {', '.join(users)}.",
             "# Change a value (any unit of the same dimension; pint reads it), say where it "
             "comes from in",
             "# 'source', and give the file to `arcsec size` or `arcsec run` with --params.",
             "", "[meta]"]
    lines += [f"{k} = {_value(v)}" for k, v in meta.items()]
    for section, table in raw.items():
        lines += ["", f"[{section}]"]
        for key, entry in table.items():
            spec = schema[f"{section}.{key}"]
            lines.append(f"# {spec.description or key}: {spec.allowed()}")
            fields = ", ".join(f"{k} = {_value(v)}" for k, v in entry.items())
            lines.append(f"{key} = {{ {fields} }}")
    return "\n".join(lines) + "\n"
