"""Property-based fuzzing of every built-in parameter file through the CLI.

hypothesis picks one entry of a built-in file and mutates it: the sign, the
unit, the magnitude (10^-400 to 10^400), NaN or infinity, the type (bool,
text, bare unit, list, table, integer), the array length, a deleted entry,
field or section, or an added key. The mutated file goes to
``arcsec plant NAME --params FILE --json`` (``arcsec run crew-spectrum
--params FILE --json`` for calibration.toml, which no plant reads), called as the
command line calls it. Every outcome is one of

* exit 0 with the JSON contract and finite poles (a valid model), or
* exit 2 with one line on stderr, ``arcsec: error: ...``, naming the file
  and a key, and the same error as one JSON object on stdout (``--json``);

anything else (another exit code, an exception escaping, a second line, an
unnamed key) fails. The default run tries a bounded number of examples per
file; the ``slow`` test many more. Examples are derandomised (the same ones on
every run) and hypothesis keeps no database in the checkout.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
import tomllib
from dataclasses import dataclass

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from arcsec.plants.registry import PARAMS_DIR, PLANTS

FILES = sorted(p.name for p in PARAMS_DIR.glob("*.toml"))
#: The plant that reads each built-in file (None: read by studies only).
PLANT_OF = {name: next((e.name for e in PLANTS.values() if e.params_file.name == name), None)
            for name in FILES}
UNITS = ("kg", "m", "s", "Hz", "N", "deg", "rad", "N*m/rad", "kg*m^2", "percent", "furlong",
         "", "1/s", "m/s^2", "dimensionless", "K")
OTHER_TYPES = (True, False, "abc", "", "kg", 3, 0, -1, [], ["a", "b"], {"x": 1}, "1e999 kg",
               "10**400 kg", "[1, 2", "nan", "1 kg kg")
FUZZ = dict(deadline=None, derandomize=True, database=None,
            suppress_health_check=[HealthCheck.function_scoped_fixture,
                                   HealthCheck.too_slow])


# --- a TOML writer for the files' shape (sections of key = value / inline tables) ---------

def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _literal(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_literal(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_literal(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def to_toml(doc: dict) -> str:
    lines = [f"{_key(k)} = {_literal(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for section, body in doc.items():
        if isinstance(body, dict):
            lines.append(f"[{_key(section)}]")
            lines += [f"{_key(k)} = {_literal(v)}" for k, v in body.items()]
    return "\n".join(lines) + "\n"


# --- mutations ---------------------------------------------------------------------------

@dataclass
class Mutation:
    kind: str
    names: tuple[str, ...]  # what an error message may name: the key, its section, a new key


_NUMBER = re.compile(r"^\s*([-+]?[0-9.]+(?:[eE][-+]?\d+)?)(.*)$")


def _numeric_text(value: str):
    m = _NUMBER.match(value)
    return (m.group(1), m.group(2)) if m else None


@st.composite
def mutated(draw, name: str):
    """A mutated copy of built-in file ``name`` (the TOML text) and what was done."""
    doc = tomllib.loads((PARAMS_DIR / name).read_text())
    sections = [s for s, body in doc.items() if isinstance(body, dict) and body]
    section = draw(st.sampled_from(sections))
    key = draw(st.sampled_from(sorted(doc[section])))
    entry = doc[section][key]
    names = (key, section, f"{section}.{key}")
    holder, field = (entry, "value") if isinstance(entry, dict) and "value" in entry else (
        doc[section], key)
    value = holder[field]
    kind = draw(st.sampled_from(["sign", "unit", "magnitude", "nan", "type", "length",
                                 "delete", "add"]))
    if kind == "sign":
        if isinstance(value, list) and value:
            i = draw(st.integers(0, len(value) - 1))
            value[i] = -value[i] if isinstance(value[i], int | float) else value[i]
        elif isinstance(value, str) and _numeric_text(value):
            number, rest = _numeric_text(value)
            holder[field] = f"-{number.lstrip('+-')}{rest}"
        else:
            holder[field] = "-1"
    elif kind == "unit":
        unit = draw(st.sampled_from(UNITS))
        if isinstance(entry, dict) and "unit" in entry:
            entry["unit"] = unit
        elif isinstance(value, str) and _numeric_text(value):
            holder[field] = f"{_numeric_text(value)[0]} {unit}".strip()
        elif isinstance(entry, dict):
            entry["unit"] = unit
        else:
            holder[field] = f"1 {unit}"
    elif kind == "magnitude":
        exponent = draw(st.integers(-400, 400))
        if isinstance(value, list) and value:
            holder[field] = [float(f"{x}e{exponent}") if isinstance(x, int | float) else x
                             for x in value]
        elif isinstance(value, str) and _numeric_text(value):
            number, rest = _numeric_text(value)
            holder[field] = f"{number}e{exponent}{rest}"
        else:
            holder[field] = f"1e{exponent}"
    elif kind == "nan":
        bad = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        if isinstance(value, list) and value:
            value[draw(st.integers(0, len(value) - 1))] = bad
        elif isinstance(value, str) and _numeric_text(value):
            holder[field] = f"{_literal(bad)}{_numeric_text(value)[1]}"
        else:
            holder[field] = bad
    elif kind == "type":
        holder[field] = draw(st.sampled_from(OTHER_TYPES))
    elif kind == "length":
        items = value if isinstance(value, list) else [value]
        holder[field] = draw(st.sampled_from([items[:-1], items + items[-1:], [],
                                              items * 2, [items]]))
    elif kind == "delete":
        what = draw(st.sampled_from(["entry", "field", "section"]))
        if what == "section":
            del doc[section]
        elif what == "field" and isinstance(entry, dict):
            del entry[draw(st.sampled_from(sorted(entry)))]
        else:
            del doc[section][key]
    else:  # add
        new = draw(st.sampled_from(["extra", "m7", "K_per_hz", "valu", "unit2"]))
        where = draw(st.sampled_from(["section", "field", "new section"]))
        if where == "new section":
            doc[f"{new}_section"] = {new: {"value": "1 kg", "source": "fuzz"}}
            new = f"{new}_section"
        elif where == "field" and isinstance(entry, dict):
            entry[new] = "1 kg"
        else:
            doc[section][new] = {"value": "1 kg", "source": "fuzz"}
        names = names + (new,)
    return to_toml(doc), Mutation(kind, names)


# --- the property -------------------------------------------------------------------------

def _cli(args) -> tuple[int, str, str]:
    """``arcsec ARGS`` in this process: exit status, stdout, stderr."""
    from arcsec.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(args)
    return code, out.getvalue(), err.getvalue()


def check_mutated_file(name: str, text: str, mutation: Mutation, tmp_path) -> None:
    path = tmp_path / name
    path.write_text(text)
    plant = PLANT_OF[name]
    args = (["plant", plant, "--params", str(path), "--json"] if plant else
            ["run", "crew-spectrum", "--params", str(path), "--out", str(tmp_path / "out"),
             "--json"])
    code, out, err = _cli(args)
    event(f"{name}: {mutation.kind} -> exit {code}")
    assert code in (0, 2), f"exit {code}\n{err}"
    if code == 0:
        if plant:
            summary = json.loads(out)
            assert summary["states"] and all(math.isfinite(x) for p in summary["poles"]
                                             for x in p)
        return
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("arcsec: error: "), err
    error = json.loads(out)  # --json: the error as one object on stdout too
    assert set(error) == {"error", "file", "key", "allowed"}, error
    assert str(path) in lines[0] and error["file"] == str(path), lines[0]
    message = lines[0][len("arcsec: error: "):]
    assert any(re.search(rf"\b{re.escape(n)}\b", message) for n in mutation.names), (
        f"{mutation}: {lines[0]}")


@pytest.fixture(autouse=True)
def _no_kept_results(fresh_runs):
    """Each run of crew-spectrum on a mutated calibration file computes afresh."""


@pytest.mark.parametrize("name", FILES)
@settings(max_examples=12, **FUZZ)
@given(data=st.data())
def test_a_mutated_parameter_file_builds_or_is_refused_naming_the_key(tmp_path, name, data):
    text, mutation = data.draw(mutated(name))
    check_mutated_file(name, text, mutation, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("name", FILES)
@settings(max_examples=100, **FUZZ)
@given(data=st.data())
def test_many_mutated_parameter_files(tmp_path, name, data):
    text, mutation = data.draw(mutated(name))
    check_mutated_file(name, text, mutation, tmp_path)


def test_the_writer_reproduces_every_built_in_file():
    for name in FILES:
        original = tomllib.loads((PARAMS_DIR / name).read_text())
        assert tomllib.loads(to_toml(original)) == original, name
