"""Study settings read by type annotation and range (framework.settings); a hypothesis fuzz."""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from typing import Literal

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arcsec.plants.params import ParamError
from arcsec.studies.framework.base import apply_sets
from arcsec.studies.framework.settings import (
    Range,
    check_value,
    parse_setting,
    setting_range,
    type_hints,
)
from arcsec.studies.registry import STUDIES

#: (study, field, annotation) of every setting of every registered study.
FIELDS = [(name, f, type_hints(module.Config)[f.name])
          for name, module in STUDIES.items() for f in dataclasses.fields(module.Config)]
FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@dataclasses.dataclass(frozen=True)
class Example:
    """A Config with a declared range, a choice and a fixed-length tuple."""

    gain: float = dataclasses.field(default=1.0, metadata={"range": (0.0, 100.0)})
    margin: float = dataclasses.field(default=0.5,
                                      metadata={"range": Range(0.0, 1.0, hi_open=True)})
    mode: Literal["fast", "exact"] = "fast"
    span_hz: tuple[float, float] = (1.0, 2.0)
    count: int = 3


def test_every_default_lies_in_its_range():
    problems = [f"{name}: {p}" for name, f, hint in FIELDS
                if (p := check_value(f, hint, getattr(STUDIES[name].Config(), f.name)))]
    assert not problems


def test_declared_ranges_and_choices():
    config = apply_sets(Example(), {"gain": "100", "margin": "0.99", "mode": "exact",
                                    "span_hz": "(3, 4)", "count": "1"})
    assert config == Example(100.0, 0.99, "exact", (3.0, 4.0), 1)
    for key, text, needle in (("gain", "100.5", ">= 0 and <= 100"),
                              ("margin", "1", "< 1"),
                              ("mode", "slow", "one of fast, exact"),
                              ("span_hz", "1", "1 items, expected 2"),
                              ("span_hz", "1, -2", "item 2 '-2'"),
                              ("count", "0", ">= 1"),
                              ("count", "1e3", "not an integer")):
        with pytest.raises(ParamError) as exc:
            apply_sets(Example(), {key: text})
        assert exc.value.key == key and needle in str(exc.value), str(exc.value)


def test_tuple_items_may_hold_bracketed_commas():
    config = STUDIES["calibration-validation"].Config
    wanted = ("H9 (1 Hz, 3.2 cm)", "H2", "H9 (2 Hz, 8.9 cm)")
    for text in ("(H9 (1 Hz, 3.2 cm), H2, H9 (2 Hz, 8.9 cm))",
                 "H9 (1 Hz, 3.2 cm), H2,H9 (2 Hz, 8.9 cm)"):
        assert apply_sets(config(), {"refit_targets": text}).refit_targets == wanted
    assert apply_sets(config(), {"refit_targets": "H9 (1 Hz, 3.2 cm)"}).refit_targets == (
        "H9 (1 Hz, 3.2 cm)",)
    for text, needle in (("(H2, H3", "unclosed '('"), ("H9 (1 Hz", "not one of the allowed")):
        with pytest.raises(ParamError, match=re.escape(needle)):
            apply_sets(config(), {"refit_targets": text})


def test_suffix_ranges():
    fields = {f.name: f for f in dataclasses.fields(STUDIES["payload-sensitivity"].Config)}
    assert setting_range(fields["iog_bandwidth_hz"], float).describe() == "> 0 and <= 1e+06 Hz"
    assert setting_range(fields["look_angle_deg"], float).describe() == ">= -180 and <= 360 deg"
    assert setting_range(fields["n_per_option"], int).describe() == ">= 1 and <= 1000000000"
    assert setting_range(fields["seed"], int).lo == 0
    assert setting_range(fields["workers"], int).lo == 0


def _value(annotation, rng: Range | None, choices: tuple | None = None):
    """A strategy for valid values of ``annotation`` within ``rng`` (or among ``choices``)."""
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if choices is not None and origin is not tuple:
        return st.sampled_from(choices)
    if annotation is bool:
        return st.booleans()
    if annotation is int:
        return st.integers(int(rng.lo), int(rng.hi))
    if annotation is float:
        return st.floats(rng.lo, rng.hi, exclude_min=rng.lo_open, exclude_max=rng.hi_open,
                         allow_nan=False)
    if annotation is str:
        return st.text(st.characters(categories=("L", "N", "P")), max_size=20).map(str.strip)
    if origin is Literal:
        return st.sampled_from(args)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return st.lists(_value(args[0], rng, choices), min_size=1, max_size=5).map(tuple)
        return st.tuples(*(_value(a, rng, choices) for a in args))
    raise TypeError(annotation)


def _text(value) -> str:
    if isinstance(value, tuple):
        return "(" + ", ".join(map(_text, value)) + ")"
    if isinstance(value, bool):
        return str(value).lower()
    return repr(value) if isinstance(value, float) else str(value)


def _number_type(annotation):
    if annotation in (int, float):
        return annotation
    if typing.get_origin(annotation) is tuple:
        return _number_type(typing.get_args(annotation)[0])
    return None


@st.composite
def valid_settings(draw):
    name, f, hint = draw(st.sampled_from(FIELDS))
    kind = _number_type(hint)
    value = draw(_value(hint, setting_range(f, kind) if kind else None,
                        f.metadata.get("choices")))
    return f, hint, value


@FUZZ
@given(valid_settings())
def test_valid_values_read_back_exactly(case):
    f, hint, value = case
    if (typing.get_origin(hint) is tuple and typing.get_args(hint)[0] is str
            and not f.metadata.get("choices")):
        # free text items cannot hold the separator or brackets (choices may: they nest)
        value = tuple(v for v in value if v and not set(v) & set(",()[]")) or ("x",)
    assert parse_setting(f, hint, _text(value)) == value


#: Text a user might type: numbers of every form, words, brackets, code, control characters.
TEXT = st.one_of(
    st.text(max_size=40),
    st.floats().map(repr),
    st.integers(-10**30, 10**30).map(str),
    st.lists(st.floats().map(repr), max_size=6).map(", ".join),
    st.lists(st.floats().map(repr), max_size=6).map(lambda xs: "(" + ",".join(xs) + ")"),
    st.sampled_from(["", "()", "[", "(1,", "True", "False", "none", "1e999", "-0", "0x10",
                     "1_000", "__import__('os')", "1 Hz", "\x1b[31m1", "١٢"]),
)


@FUZZ
@given(st.sampled_from(FIELDS), TEXT)
def test_any_text_is_read_or_refused_with_a_param_error(field_case, text):
    name, f, hint = field_case
    try:
        value = parse_setting(f, hint, text)
    except ParamError as exc:
        assert exc.key == f.name and exc.allowed
        assert "\n" not in str(exc) or "\n" in text
        return
    # accepted: the value has the annotated type and lies in the range
    kind = _number_type(hint)
    rng = setting_range(f, kind) if kind else None
    items = value if isinstance(value, tuple) else (value,)
    if typing.get_origin(hint) is tuple:
        assert isinstance(value, tuple) and len(value) >= 1
    choices = f.metadata.get("choices")
    for item in items:
        if kind is not None:
            assert type(item) is kind and math.isfinite(item) and item in rng
        if choices is not None:
            assert item in choices
    # and apply_sets gives the same value
    config = apply_sets(STUDIES[name].Config(), {f.name: text})
    assert getattr(config, f.name) == value
