"""Physically valid perturbations of the built-in parameter files, for robustness tests.

:func:`perturbed_text` scales every value of a parameter file whose unit is a
mass (kg), an inertia (kg*m^2) or a stiffness (N/m, N*m/rad) by a factor per
kind of quantity. Uniform scaling keeps every rule a file must satisfy
(positive masses, inertia triangle inequalities), so the result is a valid
system that is not the seed's.
"""

from __future__ import annotations

import re

#: unit text -> quantity kind scaled by :func:`perturbed_text`.
KINDS = {"kg": "mass", "kg*m^2": "inertia", "N/m": "stiffness", "N*m/rad": "stiffness"}

_ARRAY = re.compile(r'value = \[([^\]]*)\], unit = "([^"]+)"')
_SCALAR = re.compile(r'value = "([-+0-9.eE]+) ([^"]+)"')


def _scale_number(text: str, factor: float) -> str:
    return repr(float(text) * factor)


def perturbed_text(text: str, factors: dict[str, float]) -> str:
    """``text`` with every mass/inertia/stiffness value multiplied by ``factors[kind]``."""

    def array(m):
        factor = factors.get(KINDS.get(m[2], ""), 1.0)
        numbers = ", ".join(_scale_number(x, factor) for x in m[1].split(","))
        return f'value = [{numbers}], unit = "{m[2]}"'

    def scalar(m):
        factor = factors.get(KINDS.get(m[2], ""), 1.0)
        return f'value = "{_scale_number(m[1], factor)} {m[2]}"'

    return _SCALAR.sub(scalar, _ARRAY.sub(array, text))
