"""Parameter files: TOML with units and sources, validated against a schema.

A parameter file has a ``[meta]`` table (``kind``, ``title``, ``seed``) and one
table per concept. Every entry is an inline table::

    m4 = { value = "195 kg", source = "Table 2-1 (L1930)" }
    J3 = { value = [3.63e3, 4.29e4, 4.42e4], unit = "kg*m^2",
           source = "Table 2-1 (L1952)", corrected = "OCR reads 3.3e6; ..." }

Optional fields: ``note`` (shown beside the value), ``corrected`` (why a value
differs from the OCR), ``waive_triangle`` (why a seed inertia that breaks the
triangle inequality is kept; it is reported with the value).

Keys are dotted (``mass.m4``); they are what ``arcsec plant --set`` takes and
what ``--json`` prints. Values are stored as SI floats (or numpy arrays).
Every rule violation raises :class:`ParamError`, which names the file, the key
and the allowed range. Besides each key's own rule, every value must lie in the
physically sane range of its dimension (:data:`arcsec.plants.units.SANE_RANGES`), and
a file must be a UTF-8 text file of at most :data:`MAX_FILE_BYTES`.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pint

from arcsec.hints import did_you_mean
from arcsec.plants.units import (
    DIMENSIONS,
    SI_UNITS,
    QuantityTextError,
    is_sane,
    parse_quantity_text,
    sane_range_text,
    split_quantity,
    to_si,
    unit_dimensionality,
)

#: Largest parameter file read, in bytes.
MAX_FILE_BYTES = 1_000_000


class ParamError(ValueError):
    """Bad input: a file, key or value breaks a rule; the message names file, key and range.

    Used for every input a user types or points at (parameter files, ``--set``,
    study settings, ``--out``, study names).

    Parameters
    ----------
    file : str
        The file or the option.
    key : str or None
        The entry or setting (dotted key), or ``None``.
    problem : str
        What is wrong, with the offending value and its unit.
    allowed : str, optional
        The allowed form or range (with units).
    """

    def __init__(self, file: str, key: str | None, problem: str, allowed: str | None = None):
        self.file, self.key, self.problem, self.allowed = file, key, problem, allowed
        where = f"{file}: {key}" if key else file
        text = f"{where}: {problem}"
        if allowed:
            text += f" (allowed: {allowed})"
        super().__init__(text)

    def to_json(self) -> dict:
        """``{"error", "file", "key", "allowed"}``: the ``--json`` form of the error.

        Returns
        -------
        dict
            The full message and the ``file``, ``key`` and ``allowed`` attributes.
        """
        return {"error": str(self), "file": self.file, "key": self.key,
                "allowed": self.allowed}


#: Value rules: name -> (predicate on the SI value, human-readable allowed range).
_RULES = {
    "positive": (lambda v: v > 0, "> 0"),
    "nonnegative": (lambda v: v >= 0, ">= 0"),
    "any": (lambda v: True, "any finite value"),
    "damping_ratio": (lambda v: 0 <= v <= 1, "0 to 1"),
    "angle": (lambda v: -math.pi <= v <= math.pi, "-180 deg to 180 deg"),
}

_SHAPES = {"scalar": (), "vec2": (2,), "vec3": (3,), "inertia": (3,)}


@dataclass(frozen=True)
class Spec:
    """What one parameter key must hold: dimension, shape, value rule and meaning.

    Attributes
    ----------
    dimension : str
        A key of :data:`arcsec.plants.units.SI_UNITS`; the value is stored in that SI unit.
    shape : str
        "scalar", "vec2", "vec3" or "inertia" (3 principal moments or a 3x3 tensor).
    rule : str
        Value rule on the SI value: "positive", "nonnegative", "any", "damping_ratio"
        (0 to 1) or "angle" (-pi to pi rad).
    description : str
        Meaning of the key, for messages.
    """

    dimension: str
    shape: str = "scalar"
    rule: str = "positive"
    description: str = ""

    def allowed(self) -> str:
        """The allowed form and range in words, for messages.

        Returns
        -------
        str
            E.g. ``"a number in kg-compatible units, each > 0"``.
        """
        unit = DIMENSIONS[self.dimension] or "dimensionless"
        shape = {"scalar": "a number", "vec2": "2 numbers", "vec3": "3 numbers",
                 "inertia": "3 principal moments or a 3x3 symmetric tensor"}[self.shape]
        return f"{shape} in {unit}-compatible units, each {_RULES[self.rule][1]}"


@dataclass(frozen=True)
class Param:
    """One validated parameter: SI value, SI unit, the text it came from and its source.

    Attributes
    ----------
    key : str
        Dotted key (``mass.m4``).
    value : float or numpy.ndarray
        The value in SI units (kg, kg*m^2, rad, N*m/rad, ...).
    unit : str
        The SI unit of ``value`` (:data:`arcsec.plants.units.SI_UNITS`).
    source : str
        Where the value comes from (table and seed line, or "assumed").
    text : str
        The value as written (``"195 kg"``).
    note : str
        Note, OCR correction or waived check reported beside the value.
    """

    key: str
    value: float | np.ndarray
    unit: str
    source: str
    text: str
    note: str = ""

    def to_json(self) -> dict:
        """The ``--json`` form of the parameter.

        Returns
        -------
        dict
            ``{"value": SI value or nested list, "unit": SI unit, "source": str}`` and
            ``"note"`` when there is one.
        """
        value = self.value.tolist() if isinstance(self.value, np.ndarray) else self.value
        out = {"value": value, "unit": self.unit, "source": self.source}
        if self.note:
            out["note"] = self.note
        return out


@dataclass(frozen=True)
class ParamSet(Mapping):
    """Validated parameters of one configuration; maps dotted keys to SI values.

    Attributes
    ----------
    path : str
        The file read (or the origin of the values).
    kind : str
        ``meta.kind`` of the file, which selects the schema.
    title : str
        ``meta.title`` (the kind when absent).
    params : dict of str to Param
        The validated parameters by dotted key.
    schema : dict of str to Spec
        The schema of ``kind``.
    """

    path: str
    kind: str
    title: str
    params: dict[str, Param]
    schema: dict[str, Spec] = field(repr=False)

    def __getitem__(self, key: str):
        try:
            return self.params[key].value
        except KeyError:
            raise KeyError(_unknown_key_message(key, self.params)) from None

    def __iter__(self):
        return iter(self.params)

    def __len__(self) -> int:
        return len(self.params)

    def to_json(self) -> dict:
        """The ``--json`` form of every parameter.

        Returns
        -------
        dict
            ``{dotted key: Param.to_json()}`` sorted by key (SI values and units).
        """
        return {k: p.to_json() for k, p in sorted(self.params.items())}

    def with_overrides(self, overrides: Mapping[str, str], origin: str = "--set") -> ParamSet:
        """Return a copy with ``{key: "value unit"}`` overrides applied and validated.

        Parameters
        ----------
        overrides : mapping of str to str
            Dotted key -> quantity text (``"200 kg"``); a bare number without a unit is
            read in the unit the file used for that key.
        origin : str, optional
            Name given as the file in errors and as the source of the new values.

        Returns
        -------
        ParamSet
            The copy, with the overridden values in SI units.

        Raises
        ------
        ParamError
            If a key is unknown, a value breaks its rule, or a cross-key relation fails.
        """
        params = dict(self.params)
        for key, text in overrides.items():
            if key not in self.schema:
                raise ParamError(origin, key,
                                 "unknown key" + did_you_mean(key, self.schema, cutoff=0.5),
                                 "one of the keys `arcsec plant NAME` lists")
            spec, text = self.schema[key], text.strip()
            if not _read_text(origin, key, spec, text)[1]:
                # a bare number is read in the unit the file used for that key
                text = f"{text} {_file_unit(params[key].text)}".strip()
            params[key] = _validate_entry(origin, key, spec, {"value": text, "source": origin})
        _check_relations(origin, self.kind, params)
        return replace(self, params=params)


def _file_unit(text: str) -> str:
    """Unit text of a parameter as written in its file ("195 kg" -> "kg")."""
    return parse_quantity_text(text)[1]


def _read_text(file: str, key: str, spec: Spec, text: str) -> tuple[object, str]:
    """(magnitude as float or list, unit text) of quantity text, or a ParamError."""
    try:
        return split_quantity(text)
    except QuantityTextError as exc:
        raise ParamError(file, key, f"cannot read a quantity from {_shown(text)} ({exc})",
                         spec.allowed()) from None


def _shown(text: str) -> str:
    """Text as quoted in a message, cut to 60 characters."""
    return repr(text if len(text) <= 60 else text[:57] + "...")


def _is_number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _unknown_key_message(key: str, valid) -> str:
    return f"unknown parameter key '{key}'" + did_you_mean(key, valid, cutoff=0.5)


def _split(file: str, key: str, spec: Spec, entry: dict) -> tuple[object, str]:
    """Return (magnitude as float or list, unit text) of an entry's value."""
    raw = entry["value"]
    unit = entry.get("unit", "")
    if not isinstance(unit, str):
        raise ParamError(file, key, f"'unit' must be text, got {type(unit).__name__}",
                         spec.allowed())
    if _is_number(raw) or (isinstance(raw, list) and raw and all(
            _is_number(x) or (isinstance(x, list) and x and all(map(_is_number, x)))
            for x in raw)):
        return raw, unit
    if not isinstance(raw, str):
        raise ParamError(file, key, f"'value' must be a number, a list of numbers or text "
                         f"with a unit, got {_type_name(raw)}", spec.allowed())
    if "unit" in entry:
        raise ParamError(file, key, "give the unit either inside 'value' or as 'unit', not both")
    return _read_text(file, key, spec, raw)


def _type_name(raw) -> str:
    if isinstance(raw, bool):
        return f"the boolean {str(raw).lower()}"
    if isinstance(raw, list):
        return "a list that is not all numbers" if raw else "an empty list"
    return type(raw).__name__


def _magnitude(file: str, key: str, spec: Spec, entry: dict):
    """Return the SI magnitude (float or array) of an entry, checking dimension and shape."""
    mag, unit = _split(file, key, spec, entry)
    try:
        arr = np.asarray(mag, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ParamError(file, key, f"cannot read numbers from {_shown(str(mag))}",
                         spec.allowed()) from None
    if not np.all(np.isfinite(arr)):
        raise ParamError(file, key, f"value {entry['value']!r} is not finite (NaN or inf)",
                         spec.allowed())
    expected = _SHAPES[spec.shape]
    if arr.shape != expected and not (spec.shape == "inertia" and arr.shape == (3, 3)):
        raise ParamError(file, key, f"expected {spec.allowed().split(' in ')[0]}, "
                         f"got shape {arr.shape or 'scalar'}", spec.allowed())
    try:
        got = unit_dimensionality(unit)
        si = to_si(arr, unit, spec.dimension)
    except QuantityTextError as exc:
        raise ParamError(file, key, str(exc), spec.allowed()) from None
    except pint.DimensionalityError:
        raise ParamError(file, key, f"unit '{unit or '(none)'}' has dimension {got}, expected "
                         f"{spec.dimension} (e.g. {DIMENSIONS[spec.dimension] or '1'})",
                         spec.allowed()) from None
    si = np.asarray(si, dtype=float)
    if not np.all(np.isfinite(si)) or not all(is_sane(v, spec.dimension) for v in si.flat):
        raise ParamError(file, key, f"value {_entry_text(entry)} is outside the physically "
                         f"sane range of {spec.dimension}", sane_range_text(spec.dimension))
    return float(si) if arr.ndim == 0 else si


def _entry_text(entry: dict) -> str:
    """An entry's value as the user wrote it (cut to 60 characters)."""
    raw = entry["value"]
    text = raw if isinstance(raw, str) else f"{raw} {entry.get('unit', '')}".strip()
    return text if len(text) <= 60 else text[:57] + "..."


def _check_inertia(file: str, key: str, spec: Spec, value: np.ndarray,
                   waive_triangle: bool = False) -> np.ndarray:
    tensor = np.diag(value) if value.shape == (3,) else value
    if not np.allclose(tensor, tensor.T, rtol=1e-9, atol=0):
        raise ParamError(file, key, "inertia tensor is not symmetric", spec.allowed())
    moments = np.linalg.eigvalsh(tensor)
    if moments.min() <= 0:
        raise ParamError(file, key, f"inertia is not positive definite (principal moments "
                         f"{np.array2string(moments, precision=4)} kg*m^2)", spec.allowed())
    a, b, c = np.sort(moments)
    if a + b < c * (1 - 1e-9) and not waive_triangle:
        raise ParamError(file, key, f"principal moments {a:.6g}, {b:.6g}, {c:.6g} kg*m^2 "
                         f"break the triangle inequality ({a:.6g} + {b:.6g} < {c:.6g})",
                         "each principal moment <= the sum of the other two")
    return value


def _validate_entry(file: str, key: str, spec: Spec, entry) -> Param:
    if not isinstance(entry, dict) or "value" not in entry:
        raise ParamError(file, key, "each entry must be an inline table with 'value' and "
                         "'source', e.g. { value = \"195 kg\", source = \"Table 2-1\" }")
    extra = set(entry) - {"value", "unit", "source", "corrected", "note", "waive_triangle"}
    if extra:
        raise ParamError(file, key, f"unknown field(s) {sorted(extra)} in entry",
                         "value, unit, source, corrected, note, waive_triangle")
    if not entry.get("source"):
        raise ParamError(file, key, "entry has no 'source' (table and seed line, or 'assumed')")
    value = _magnitude(file, key, spec, entry)
    ok = _RULES[spec.rule][0]
    checked = np.diag(value) if np.ndim(value) == 2 else np.ravel(value)
    if not np.all([ok(v) for v in checked]):
        raise ParamError(file, key, f"value {_entry_text(entry)} is out of range",
                         spec.allowed())
    if spec.shape == "inertia":
        value = _check_inertia(file, key, spec, value, bool(entry.get("waive_triangle")))
    text = entry["value"] if isinstance(entry["value"], str) else (
        f"{entry['value']} {entry.get('unit', '')}".strip())
    note = entry.get("corrected") or entry.get("note") or ""
    if entry.get("corrected"):
        note = "corrected from the OCR: " + entry["corrected"]
    if entry.get("waive_triangle"):
        note = (note + "; " if note else "") + (
            "triangle inequality waived: " + str(entry["waive_triangle"]))
    return Param(key, value, SI_UNITS[spec.dimension], str(entry["source"]), text, note)


#: Cross-key checks per kind: (kind, description, predicate on the value dict).
_RELATIONS: list[tuple[str, str, object]] = []


def relation(kind: str, description: str):
    """Register a cross-key check for parameter files of ``kind``.

    Parameters
    ----------
    kind : str
        ``meta.kind`` of the files checked.
    description : str
        The relation in words, shown as the allowed range of a failure.

    Returns
    -------
    callable
        Decorator registering ``fn(values) -> (key, problem) or None``, where ``values``
        maps dotted keys to SI values; it returns ``fn`` unchanged.
    """

    def register(fn):
        _RELATIONS.append((kind, description, fn))
        return fn

    return register


def _check_relations(file: str, kind: str, params: dict[str, Param]) -> None:
    values = {k: p.value for k, p in params.items()}
    for rel_kind, description, fn in _RELATIONS:
        if rel_kind == kind:
            problem = fn(values)
            if problem:
                key, text = problem
                raise ParamError(file, key, text, description)


def read_text_file(path: Path, allowed: str) -> str:
    """The text of a UTF-8 file of at most :data:`MAX_FILE_BYTES`, or a ParamError naming it.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    allowed : str
        What the file should be, for the error's allowed form.

    Returns
    -------
    str
        The decoded text.

    Raises
    ------
    ParamError
        If the file is missing, not a regular file, too large, unreadable, binary or
        not UTF-8.
    """
    file = str(path)
    try:
        if not path.exists():
            raise ParamError(file, None, "file not found", allowed)
        if path.is_dir():
            raise ParamError(file, None, "is a directory, not a file", allowed)
        if not path.is_file():
            raise ParamError(file, None, "is not a regular file", allowed)
        if path.stat().st_size > MAX_FILE_BYTES:
            raise ParamError(file, None, f"file of {path.stat().st_size} bytes is too large "
                             f"(at most {MAX_FILE_BYTES})", allowed)
        data = path.read_bytes()
    except OSError as exc:
        raise ParamError(file, None, f"cannot read the file ({exc.strerror or exc})",
                         allowed) from None
    if b"\0" in data:
        raise ParamError(file, None, "is a binary file (it contains NUL bytes)", allowed)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ParamError(file, None, f"is not UTF-8 text (byte 0x{data[exc.start]:02x} on "
                         f"line {line})", allowed) from None


def load_params(path: str | Path, schemas: Mapping[str, dict[str, Spec]]) -> ParamSet:
    """Read and validate a parameter file against the schema of its ``meta.kind``.

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML parameter file.
    schemas : mapping of str to dict of str to Spec
        Schema per kind: dotted key -> :class:`Spec`.

    Returns
    -------
    ParamSet
        The validated parameters, as SI values.

    Raises
    ------
    ParamError
        If the file cannot be read (:func:`read_text_file`) or is malformed TOML, the
        kind is missing or unknown, a key is unknown or missing, or an entry or relation
        breaks its rule.
    """
    path = Path(path)
    file = str(path)
    text = read_text_file(path, "a parameter file (TOML, UTF-8)")
    key = (file, text, id(schemas))
    memo = _LOADED.get(key)
    if memo is not None and memo[0] is schemas:
        return memo[1]
    params = _parse(file, text, schemas)
    for p in params.params.values():
        if isinstance(p.value, np.ndarray):
            p.value.setflags(write=False)
    if len(_LOADED) >= _LOADED_MAX:
        del _LOADED[next(iter(_LOADED))]
    _LOADED[key] = (schemas, params)
    return params


#: Files already validated: ``(path, text, id(schemas)) -> (schemas, ParamSet)``, oldest
#: first. The file is read on every call, so an edit is seen; the arrays of a returned
#: ParamSet are read-only, so no caller can change what the next one gets.
_LOADED: dict[tuple[str, str, int], tuple[Mapping, ParamSet]] = {}
_LOADED_MAX = 256


def _parse(file: str, text: str, schemas: Mapping[str, dict[str, Spec]]) -> ParamSet:
    """Validate the text of parameter file ``file`` (:func:`load_params` without the memo)."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParamError(file, None, f"malformed TOML: {exc}") from None
    except RecursionError:
        raise ParamError(file, None, "malformed TOML: arrays or tables nested too deeply",
                         "a parameter file (TOML, UTF-8)") from None
    meta = raw.pop("meta", None)
    if not isinstance(meta, dict) or "kind" not in meta:
        raise ParamError(file, "meta.kind", "missing [meta] table with a 'kind'",
                         ", ".join(sorted(schemas)))
    kind = meta["kind"]
    if not isinstance(kind, str) or kind not in schemas:
        raise ParamError(file, "meta.kind", f"unknown kind {kind!r}"
                         + did_you_mean(str(kind), schemas, cutoff=0.5), ", ".join(sorted(schemas)))
    schema = schemas[kind]
    entries: dict[str, object] = {}
    for section, table in raw.items():
        if not isinstance(table, dict):
            raise ParamError(file, section, "top-level entries must be [section] tables")
        for name, entry in table.items():
            entries[f"{section}.{name}"] = entry
    for key in entries:
        if key not in schema:
            raise ParamError(file, key, "unknown key" + did_you_mean(key, schema, cutoff=0.5),
                             f"keys of kind '{kind}'")
    missing = [k for k in schema if k not in entries]
    if missing:
        spec = schema[missing[0]]
        raise ParamError(file, missing[0], f"missing key ({spec.description or spec.dimension})"
                         + (f"; {len(missing) - 1} more missing" if len(missing) > 1 else ""),
                         spec.allowed())
    params = {k: _validate_entry(file, k, schema[k], entries[k]) for k in schema}
    _check_relations(file, kind, params)
    return ParamSet(file, kind, str(meta.get("title", kind)), params, schema)
