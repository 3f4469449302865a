"""Routh–Hurwitz stability test in exact rational arithmetic.

:func:`routh_array` builds the Routh array of a real polynomial (coefficients
highest power first). Floats are converted exactly to fractions, so the sign
pattern is never blurred by rounding. The two marginal cases are handled the
textbook way:

* a zero first element in an otherwise non-zero row is replaced by a symbolic
  ε > 0; entries are kept as exact rational functions of ε and their signs are
  taken in the limit ε → 0+;
* an all-zero row is replaced by the derivative of the auxiliary polynomial
  formed from the row above (the even factor holding the roots placed
  symmetrically about the origin).

The root counts are exact in every case: roots at the origin (trailing zero
coefficients) are removed first, ``g = gcd(even part, odd part)`` collects
every root pair symmetric about the origin, the Routh array of ``p / g`` (no
such pairs, so ε is always safe) counts its right-half-plane roots, and the
imaginary-axis roots of ``g(s) = h(s²)`` are the negative real roots of ``h``,
counted with a Sturm sequence. This agrees with the textbook sign-change count
and auxiliary-polynomial rule except where a zero first element precedes the
all-zero row, where the textbook ε method hides the jω roots.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from fractions import Fraction

Poly = tuple[Fraction, ...]  # coefficients in ascending powers of ε (or of s, for gcd)


def _trim(p) -> Poly:
    p = list(p)
    while p and p[-1] == 0:
        p.pop()
    return tuple(p)


def _sub(p: Poly, q: Poly) -> Poly:
    n = max(len(p), len(q))
    return _trim((p[i] if i < len(p) else 0) - (q[i] if i < len(q) else 0) for i in range(n))


def _mul(p: Poly, q: Poly) -> Poly:
    if not p or not q:
        return ()
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] += a * b
    return _trim(out)


def _divmod(p: Poly, q: Poly) -> tuple[Poly, Poly]:
    quotient = [Fraction(0)] * max(len(p) - len(q) + 1, 0)
    rem = list(p)
    for shift in range(len(p) - len(q), -1, -1):
        factor = rem[shift + len(q) - 1] / q[-1]
        quotient[shift] = factor
        for i, b in enumerate(q):
            rem[shift + i] -= factor * b
    return _trim(quotient), _trim(rem[:len(q) - 1])


def _gcd(p: Poly, q: Poly) -> Poly:
    while q:
        p, q = q, _divmod(p, q)[1]
    return tuple(c / p[-1] for c in p)


def _lowest(p: Poly) -> tuple[int, Fraction]:
    """(order, coefficient) of the lowest-order non-zero term."""
    return next((i, c) for i, c in enumerate(p) if c != 0)


@dataclass(frozen=True)
class _EpsRational:
    """Exact rational function num(ε)/den(ε) in lowest terms."""

    num: Poly
    den: Poly

    @classmethod
    def make(cls, num: Poly, den: Poly) -> _EpsRational:
        num, den = _trim(num), _trim(den)
        if not num:
            return cls((), (Fraction(1),))
        g = _gcd(num, den)
        num, den = _divmod(num, g)[0], _divmod(den, g)[0]
        return cls(tuple(c / den[-1] for c in num), tuple(c / den[-1] for c in den))

    @classmethod
    def const(cls, c) -> _EpsRational:
        return cls.make((Fraction(c),), (Fraction(1),))

    def __sub__(self, other):
        return _EpsRational.make(_sub(_mul(self.num, other.den), _mul(other.num, self.den)),
                                 _mul(self.den, other.den))

    def __mul__(self, other):
        return _EpsRational.make(_mul(self.num, other.num), _mul(self.den, other.den))

    def __truediv__(self, other):
        return _EpsRational.make(_mul(self.num, other.den), _mul(self.den, other.num))

    def is_zero(self) -> bool:
        return not self.num

    def sign(self) -> int:
        """Sign as ε → 0+."""
        if not self.num:
            return 0
        return (1 if _lowest(self.num)[1] > 0 else -1) * (1 if _lowest(self.den)[1] > 0 else -1)

    def limit(self) -> float:
        """Value as ε → 0+ (0, finite or ±inf)."""
        if not self.num:
            return 0.0
        (kn, cn), (kd, cd) = _lowest(self.num), _lowest(self.den)
        if kn > kd:
            return 0.0
        return float(cn / cd) if kn == kd else math.copysign(math.inf, cn / cd)


_EPS = _EpsRational.make((Fraction(0), Fraction(1)), (Fraction(1),))


@dataclass(frozen=True)
class RouthResult:
    """Routh array of a polynomial and its root counts.

    Attributes
    ----------
    coefficients : tuple of Fraction
        The exact input coefficients (highest power first) with leading zeros and
        roots at the origin removed.
    array : tuple of tuple of float
        One row per power ``s^n .. s^0`` with the ε → 0+ limits of the entries
        (±inf where an entry diverges, 0 for an ε placeholder).
    first_column_signs : tuple of int
        Signs of the first column as ε → 0+ (ε counts as positive).
    epsilon_rows : tuple of int
        Powers of s whose row needed ε.
    auxiliary_rows : tuple of int
        Powers of s whose row became the auxiliary-polynomial derivative.
    n_rhp : int
        Roots of the original polynomial in the open right half-plane, with multiplicity.
    n_imaginary : int
        Roots on the imaginary axis, origin included, with multiplicity.
    n_lhp : int
        Roots in the open left half-plane, with multiplicity.
    """

    coefficients: tuple[Fraction, ...]
    array: tuple[tuple[float, ...], ...]
    first_column_signs: tuple[int, ...]
    epsilon_rows: tuple[int, ...]
    auxiliary_rows: tuple[int, ...]
    n_rhp: int
    n_imaginary: int
    n_lhp: int

    @property
    def degree(self) -> int:
        """Degree of the original polynomial (number of roots)."""
        return self.n_rhp + self.n_imaginary + self.n_lhp

    @property
    def hurwitz(self) -> bool:
        """True when every root has a negative real part."""
        return self.n_rhp == 0 and self.n_imaginary == 0

    @property
    def sign_changes(self) -> int:
        """Sign changes down the first column: the textbook count of right-half-plane roots."""
        return _sign_changes(self.first_column_signs)

    def to_dict(self) -> dict:
        """The result as JSON-ready lists and numbers.

        Returns
        -------
        dict
            Every attribute, coefficients as floats and tuples as lists.
        """
        return {"coefficients": [float(c) for c in self.coefficients],
                "array": [list(r) for r in self.array],
                "first_column_signs": list(self.first_column_signs),
                "epsilon_rows": list(self.epsilon_rows),
                "auxiliary_rows": list(self.auxiliary_rows),
                "n_rhp": self.n_rhp, "n_imaginary": self.n_imaginary, "n_lhp": self.n_lhp}


def _fraction(c) -> Fraction:
    if isinstance(c, numbers.Rational):
        return Fraction(int(c.numerator), int(c.denominator))
    value = float(c)
    if not math.isfinite(value):
        raise ValueError(f"polynomial coefficients must be finite, got {c!r}")
    return Fraction(value)


def _table(coeffs: list[Fraction]):
    """Textbook Routh table of a polynomial with non-zero constant term.

    Returns (rows of _EpsRational, powers whose first element became ε,
    powers whose all-zero row became the auxiliary-polynomial derivative).
    """
    n = len(coeffs) - 1
    width = n // 2 + 1
    zero = _EpsRational.const(0)
    rows = [[_EpsRational.const(c) for c in coeffs[k::2]] for k in (0, 1)]
    for r in rows:
        r += [zero] * (width - len(r))
    eps_powers, aux_powers = [], []
    for i in range(1, n + 1):
        if i == len(rows):
            above, row = rows[i - 2], rows[i - 1]
            rows.append([(row[0] * (above[j + 1] if j + 1 < width else zero)
                          - above[0] * (row[j + 1] if j + 1 < width else zero)) / row[0]
                         for j in range(width)])
        row = rows[i]
        if all(e.is_zero() for e in row):
            d = n - i + 1  # the auxiliary polynomial has the powers d, d - 2, ... of the row above
            aux_powers.append(n - i)
            rows[i] = [e * _EpsRational.const(d - 2 * j) for j, e in enumerate(rows[i - 1])]
        elif row[0].is_zero():
            eps_powers.append(n - i)
            row[0] = _EPS
    return rows, eps_powers, aux_powers


def _sign_changes(signs) -> int:
    signs = [x for x in signs if x != 0]
    return sum(a != b for a, b in zip(signs[:-1], signs[1:], strict=True))


def _derivative(p: Poly) -> Poly:
    return _trim(k * c for k, c in enumerate(p) if k > 0)


def _distinct_negative_roots(h: Poly) -> int:
    """Distinct real roots of ``h`` (ascending coefficients, h(0) != 0) in (-inf, 0): Sturm."""
    seq = [h, _derivative(h)]
    while seq[-1] and len(seq[-1]) > 1:
        rem = _divmod(seq[-2], seq[-1])[1]
        if not rem:
            break
        seq.append(tuple(-c for c in rem))
    seq = [q for q in seq if q]
    at_minus_inf = [(1 if q[-1] > 0 else -1) * (-1) ** (len(q) - 1) for q in seq]
    at_zero = [(q[0] > 0) - (q[0] < 0) for q in seq]
    return _sign_changes(at_minus_inf) - _sign_changes(at_zero)


def _symmetric_counts(g: Poly) -> tuple[int, int]:
    """(n_rhp, n_imaginary) of an even polynomial g(s) = h(s²) with g(0) != 0."""
    h = g[0::2]
    negative = 0  # negative roots of h, with multiplicity: distinct roots of h, gcd(h, h'), ...
    while len(h) > 1:
        negative += _distinct_negative_roots(h)
        h = _gcd(h, _derivative(h))
    n_imag = 2 * negative
    return (len(g) - 1 - n_imag) // 2, n_imag


def _counts(coeffs: list[Fraction]) -> tuple[int, int]:
    """(n_rhp, n_imaginary) of a polynomial with non-zero constant term."""
    ascending = tuple(coeffs[::-1])
    even = _trim(c if k % 2 == 0 else 0 for k, c in enumerate(ascending))
    odd = _trim(c if k % 2 == 1 else 0 for k, c in enumerate(ascending))
    g = _gcd(even, odd)
    rest = _divmod(ascending, g)[0]
    rest_rhp = _sign_changes([r[0].sign() for r in _table(list(rest[::-1]))[0]]) \
        if len(rest) > 1 else 0
    g_rhp, g_imag = _symmetric_counts(g) if len(g) > 1 else (0, 0)
    return rest_rhp + g_rhp, g_imag


def routh_array(coeffs) -> RouthResult:
    """Routh array and root counts of ``coeffs[0] s^n + ... + coeffs[n]``.

    Parameters
    ----------
    coeffs : sequence of int, float or Fraction
        Real, finite coefficients, highest power first (units of the polynomial's
        variable do not matter; only signs and ratios enter).

    Returns
    -------
    RouthResult
        The array, its first-column signs and the exact root counts.

    Raises
    ------
    ValueError
        If every coefficient is zero (a non-finite coefficient raises ValueError too).
    """
    values = [_fraction(c) for c in coeffs]
    while values and values[0] == 0:
        values.pop(0)
    if not values:
        raise ValueError("the zero polynomial has no Routh array")
    n_origin = 0
    while values[-1] == 0:
        values.pop()
        n_origin += 1
    if len(values) == 1:
        return RouthResult(tuple(values), ((float(values[0]),),), (1 if values[0] > 0 else -1,),
                           (), (), 0, n_origin, 0)
    rows, eps_powers, aux_powers = _table(values)
    n_rhp, n_imag = _counts(values)
    return RouthResult(
        coefficients=tuple(values),
        array=tuple(tuple(e.limit() for e in r) for r in rows),
        first_column_signs=tuple(r[0].sign() for r in rows),
        epsilon_rows=tuple(eps_powers), auxiliary_rows=tuple(aux_powers),
        n_rhp=n_rhp, n_imaginary=n_imag + n_origin, n_lhp=len(values) - 1 - n_rhp - n_imag)
