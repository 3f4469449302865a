"""Routh array: textbook special cases and random polynomials against numpy.roots."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsec.design.routh import routh_array


def test_regular_array_has_textbook_entries():
    r = routh_array([1, 10, 31, 1030])  # s³ + 10 s² + 31 s + 1030
    assert r.array == ((1.0, 31.0), (10.0, 1030.0), (-72.0, 0.0), (1030.0, 0.0))
    assert r.n_rhp == 2 and r.n_lhp == 1 and r.sign_changes == 2 and not r.hurwitz
    assert r.epsilon_rows == () and r.auxiliary_rows == ()


def test_zero_first_element_uses_epsilon():
    r = routh_array([1, 2, 2, 4, 11, 10])  # s⁵ + 2s⁴ + 2s³ + 4s² + 11s + 10
    assert r.epsilon_rows == (3,)
    assert r.first_column_signs == (1, 1, 1, -1, 1, 1)
    assert r.array[3][0] == -math.inf  # 4 - 12/ε
    assert (r.n_rhp, r.n_imaginary, r.n_lhp) == (2, 0, 3)
    assert routh_array([1, 1, 2, 2, 3]).n_rhp == 2  # s⁴ + s³ + 2s² + 2s + 3


@pytest.mark.parametrize("coeffs, aux_row, counts", [
    ([1, 2, 1, 2], 1, (0, 2, 1)),                  # (s + 2)(s² + 1)
    ([1, 1, 3, 2, 2], 1, (0, 2, 2)),               # (s² + 2)(s² + s + 1)
    ([1, 2, 8, 12, 20, 16, 16], 3, (0, 4, 2)),     # aux 2s⁴ + 12s² + 16: ±j√2, ±2j
    ([1, 0, 0, 0, -1], 3, (1, 2, 1)),              # s⁴ - 1: aux at once, then ε
])
def test_all_zero_row_uses_auxiliary_derivative(coeffs, aux_row, counts):
    r = routh_array(coeffs)
    assert r.auxiliary_rows[0] == aux_row
    assert (r.n_rhp, r.n_imaginary, r.n_lhp) == counts
    assert r.sign_changes == counts[0]


def test_epsilon_before_zero_row_still_counts_jw_roots():
    """(s² + 1)(s⁴ + s³ + 2s² + 2s + 3): the textbook ε step hides the jω pair."""
    r = routh_array(np.polymul([1, 0, 1], [1, 1, 2, 2, 3]))
    assert r.epsilon_rows and not r.auxiliary_rows
    assert (r.n_rhp, r.n_imaginary, r.n_lhp) == (2, 2, 2)


def test_roots_at_origin_and_leading_zeros():
    r = routh_array([0, 1, 3, 2, 0, 0])  # s² (s + 1)(s + 2)
    assert (r.n_rhp, r.n_imaginary, r.n_lhp) == (0, 2, 2) and r.degree == 4
    assert routh_array([-1, -3, -2]).hurwitz  # sign of the polynomial does not matter
    assert routh_array([5]).degree == 0


def test_exact_for_float_and_fraction_input():
    r = routh_array([1.0, Fraction(1, 3), 0.1, np.float64(1e-3)])
    assert r.coefficients[1] == Fraction(1, 3) and r.coefficients[2] == Fraction(0.1)
    assert json.loads(json.dumps(r.to_dict()))["n_lhp"] == r.n_lhp


def test_bad_input():
    with pytest.raises(ValueError, match="zero polynomial"):
        routh_array([0, 0])
    with pytest.raises(ValueError, match="finite"):
        routh_array([1, math.nan, 1])


def _numpy_counts(coeffs, tol=1e-6):
    roots = np.roots(np.asarray(coeffs, dtype=float))
    return (int(np.sum(roots.real > tol)), int(np.sum(np.abs(roots.real) <= tol)),
            int(np.sum(roots.real < -tol)))


# Roots with |Re| >= 0.2 and moduli <= 3, at least 0.3 apart: coefficient rounding
# cannot move any of them across the imaginary axis.
_root = st.tuples(st.floats(0.2, 2.0), st.sampled_from([-1, 1]), st.floats(0.0, 2.0))


def _separated(roots):
    pts = [complex(s * re, im) for re, s, im in roots]
    pts += [p.conjugate() for p in pts if p.imag > 0]
    return all(abs(a - b) > 0.3 for i, a in enumerate(pts) for b in pts[i + 1:])


@settings(max_examples=150, deadline=None)
@given(st.lists(_root, min_size=1, max_size=5).filter(_separated),
       st.floats(0.1, 10.0))
def test_sign_changes_count_rhp_roots(roots, gain):
    poly = np.array([gain])
    for re, sign, im in roots:
        factor = [1, -2 * sign * re, re**2 + im**2] if im > 1e-3 else [1, -sign * re]
        poly = np.polymul(poly, factor)
    r = routh_array(poly)
    expected = _numpy_counts(poly)
    assert (r.n_rhp, r.n_imaginary, r.n_lhp) == expected
    assert r.sign_changes == expected[0]


@settings(max_examples=80, deadline=None)
@given(st.lists(st.integers(-4, 4).filter(bool), min_size=1, max_size=4),
       st.lists(st.integers(1, 5), min_size=1, max_size=2),
       st.integers(0, 2))
def test_integer_polynomials_with_jw_roots(real_roots, jw_squares, n_origin):
    """(s - r_1)...(s - r_m) (s² + w_1²)... s^k with integer data: exact expected counts."""
    poly = [1]
    for r in real_roots:
        poly = np.polymul(poly, [1, -r])
    for w2 in jw_squares:
        poly = np.polymul(poly, [1, 0, w2])
    poly = np.polymul(poly, [1] + [0] * n_origin)
    result = routh_array([int(c) for c in poly])
    assert result.n_rhp == sum(r > 0 for r in real_roots)
    assert result.n_imaginary == 2 * len(jw_squares) + n_origin
    assert result.n_lhp == sum(r < 0 for r in real_roots)
