"""The telescope family of the payload-sensitivity sweep: ranges, samples, plant overrides.

A payload is a telescope described by seven factors (:data:`FACTORS`): mass m
(kg); the RMS extents s_x, s_y, s_z of its mass about its CM along its own
axes (m, z the optical axis); the distance h of its CM from the gimbal point
along the optical axis (m); the frequency of the interface that carries it
(Hz); the look angle (deg). Its principal inertias
``J_x = m (s_y^2 + s_z^2)``, ``J_y = m (s_x^2 + s_z^2)``, ``J_z = m (s_x^2 + s_y^2)``
(kg*m^2) satisfy the triangle inequality by construction
(``J_x + J_y - J_z = 2 m s_z^2 > 0``).

:meth:`PayloadFamily.unit_sample` draws a Latin hypercube in the unit cube
(``scipy.stats.qmc.LatinHypercube``, seeded); :meth:`PayloadFamily.physical`
maps it onto the ranges, logarithmically for the scale factors (mass, extents,
frequency). Every option sees the same unit sample (common random numbers),
with its own range of CM offset.

How a payload enters each option's plant (:func:`plant_overrides`):

* IOG and SEPB: the telescope is body 6: ``mass.m6``, ``inertia.J6``,
  ``geometry.r4 = h - (r2 + r3)`` along the optical axis (the gimbal point
  is the hinge), ``pointing.look_angle``, and the telescope interface 5-6 at
  the sampled frequency with the seed's form ``k = J6 (2 pi f)^2``,
  ``d = 2 (0.01) J6 (2 pi f)`` (Table 2-1, L2159-2186).
* FP: the telescope rides on locked positioning gimbals on pallet body 3,
  so body 3 becomes a rigid composite: the Table 2-3 body 3 less the seed's
  telescope (Table 2-1 m6, J6, taken to sit at the body-3 CM) plus the
  sampled telescope, its CM at ``h`` along the optical axis rotated by the
  look angle about y. The composite mass, CM shift (``geometry.R230``, with
  ``geometry.RE30`` moved back so the 2-3 interface stays in place) and
  inertia (parallel axis with the reduced mass) follow; products of inertia
  are dropped (the plant takes principal moments in body-3 axes). The 2-3
  interface runs at the sampled rotational frequency with the seed's forms
  ``k = J3 (2 pi f)^2``, ``K = (m3/4)(2 pi)^2`` per Hz^2 (Table 2-3 notes).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from arcsec.plants.multibody import rotation
from arcsec.plants.params import ParamSet

OPTIONS = ("iog", "sepb", "fp")
FACTORS = ("mass_kg", "extent_x_m", "extent_y_m", "extent_z_m", "cm_offset_m",
           "interface_hz", "look_angle_deg")
#: Damping ratio of the structural interfaces in the seed's ``2 (0.01) J (2 pi f)`` form.
INTERFACE_DAMPING = 0.01
_TWO_PI = 2 * np.pi


@dataclass(frozen=True)
class FactorRange:
    """Closed range ``[lo, hi]`` of one factor, sampled uniformly or log-uniformly.

    Attributes
    ----------
    lo, hi : float
        Ends of the range, in the factor's unit (see :data:`FACTORS`).
    log : bool, optional
        Map logarithmically (for scale factors; needs ``lo > 0``).
    """

    lo: float
    hi: float
    log: bool = False

    def __post_init__(self):
        if not self.lo <= self.hi or (self.log and self.lo <= 0):
            raise ValueError(f"bad factor range [{self.lo}, {self.hi}] (log: {self.log})")

    def map(self, u: np.ndarray) -> np.ndarray:
        """Values for unit-interval coordinates ``u``.

        Parameters
        ----------
        u : numpy.ndarray
            Coordinates in [0, 1].

        Returns
        -------
        numpy.ndarray
            Factor values in the factor's unit, same shape.
        """
        if self.log:
            return self.lo * (self.hi / self.lo) ** u
        return self.lo + (self.hi - self.lo) * u


@dataclass(frozen=True)
class PayloadFamily:
    """Factor ranges of the telescope family.

    Attributes
    ----------
    mass_kg : FactorRange
        Telescope mass, kg.
    extent_m : FactorRange
        RMS extent of the mass along each own axis, m (shared by x, y, z).
    offset_m : Mapping of str to FactorRange
        CM-offset range of each option, m.
    interface_hz : FactorRange
        Interface frequency, Hz.
    look_angle_deg : FactorRange
        Look angle, degrees.
    """

    mass_kg: FactorRange
    extent_m: FactorRange
    offset_m: Mapping[str, FactorRange]
    interface_hz: FactorRange
    look_angle_deg: FactorRange

    def ranges(self, option: str) -> tuple[FactorRange, ...]:
        """The range of every factor (order of :data:`FACTORS`) for ``option``.

        Parameters
        ----------
        option : str
            Option name, a key of ``offset_m``.

        Returns
        -------
        tuple of FactorRange
            Seven ranges, units as in :data:`FACTORS`.
        """
        return (self.mass_kg, self.extent_m, self.extent_m, self.extent_m,
                self.offset_m[option], self.interface_hz, self.look_angle_deg)

    @staticmethod
    def unit_sample(n: int, seed: int) -> np.ndarray:
        """Latin-hypercube sample of ``n`` points in the unit cube.

        Parameters
        ----------
        n : int
            Number of points.
        seed : int
            Seed of ``scipy.stats.qmc.LatinHypercube``.

        Returns
        -------
        numpy.ndarray
            Shape (n, 7), values in [0, 1].
        """
        return qmc.LatinHypercube(d=len(FACTORS), seed=seed).random(n)

    def physical(self, option: str, unit: np.ndarray) -> np.ndarray:
        """Factor values (columns of :data:`FACTORS`) of unit-cube points for ``option``.

        Parameters
        ----------
        option : str
            Option name, a key of ``offset_m``.
        unit : numpy.ndarray
            Unit-cube points, shape (n, 7).

        Returns
        -------
        numpy.ndarray
            Shape (n, 7): kg, m, m, m, m, Hz, degrees.
        """
        return np.column_stack([r.map(unit[:, j]) for j, r in enumerate(self.ranges(option))])


@dataclass(frozen=True)
class Payload:
    """One telescope: the factors of :data:`FACTORS`.

    Attributes
    ----------
    mass_kg : float
        Mass, kg.
    extent_m : tuple of float
        RMS extents of the mass along its own x, y, z axes, m.
    cm_offset_m : float
        Distance of its CM from the gimbal point along the optical axis, m.
    interface_hz : float
        Frequency of the interface that carries it, Hz.
    look_angle_deg : float
        Look angle, degrees.
    """

    mass_kg: float
    extent_m: tuple[float, float, float]
    cm_offset_m: float
    interface_hz: float
    look_angle_deg: float

    @classmethod
    def from_row(cls, row) -> Payload:
        """The payload of one row of :meth:`PayloadFamily.physical`.

        Parameters
        ----------
        row : sequence of float
            Seven factor values in the order of :data:`FACTORS` (kg, m, m, m, m, Hz, degrees).

        Returns
        -------
        Payload
            The telescope.
        """
        m, sx, sy, sz, h, f, look = (float(v) for v in row)
        return cls(m, (sx, sy, sz), h, f, look)

    @property
    def inertia_kgm2(self) -> np.ndarray:
        """Principal inertias about the CM, own axes (kg*m^2)."""
        s2 = np.square(self.extent_m)
        return self.mass_kg * (s2.sum() - s2)


def _vector(values, unit: str) -> str:
    """Override text of a 3-vector; ``repr`` keeps every float exact."""
    return "[" + ", ".join(repr(float(v)) for v in values) + f"] {unit}"


def _rotational_interface(section: str, inertia: np.ndarray, f_hz: float) -> dict[str, str]:
    """Rotational interface at ``f_hz`` in the seed's ``J (2 pi f)^2`` form."""
    return {f"{section}.f_rotational": f"{f_hz!r} Hz",
            f"{section}.k_per_hz2": _vector(inertia * _TWO_PI**2, "N*m/rad/Hz^2"),
            f"{section}.d_per_hz": _vector(2 * INTERFACE_DAMPING * inertia * _TWO_PI,
                                           "N*m*s/rad/Hz")}


def gimbal_overrides(payload: Payload, base: ParamSet) -> dict[str, str]:
    """IOG or SEPB overrides that make ``payload`` the telescope (body 6).

    Parameters
    ----------
    payload : Payload
        The telescope.
    base : ParamSet
        The option's parameter set (for the gimbal arm ``r2 + r3``).

    Returns
    -------
    dict of str to str
        ``mass.m6`` (kg), ``inertia.J6`` (kg*m^2), ``geometry.r4`` (m),
        ``pointing.look_angle`` (deg) and the 5-6 interface stiffness and damping, as
        value strings with units.
    """
    arm = float((base["geometry.r2"] + base["geometry.r3"])[2])
    J = payload.inertia_kgm2
    return {"mass.m6": f"{payload.mass_kg!r} kg", "inertia.J6": _vector(J, "kg*m^2"),
            "geometry.r4": _vector([0.0, 0.0, payload.cm_offset_m - arm], "m"),
            "pointing.look_angle": f"{payload.look_angle_deg!r} deg",
            **_rotational_interface("interface_56", J, payload.interface_hz)}


def pallet_overrides(payload: Payload, base: ParamSet, reference_mass_kg: float,
                     reference_inertia_kgm2: np.ndarray) -> dict[str, str]:
    """FP overrides: body 3 as pallet structure plus ``payload`` on locked gimbals.

    Parameters
    ----------
    payload : Payload
        The telescope.
    base : ParamSet
        The ``ips-fp`` parameter set.
    reference_mass_kg : float
        Mass of the telescope the Table 2-3 body 3 already holds, kg.
    reference_inertia_kgm2 : numpy.ndarray
        Its principal inertias, kg*m^2.

    Returns
    -------
    dict of str to str
        ``mass.m3`` (kg), ``inertia.J3`` (kg*m^2), ``geometry.R230`` and
        ``geometry.RE30`` (m), ``interface_23.K_per_hz2`` (N/m/Hz^2),
        ``interface_23.D_per_hz`` (N*s/m/Hz) and the rotational interface terms, as
        value strings with units.
    """
    m_struct = base["mass.m3"] - reference_mass_kg
    J_struct = base["inertia.J3"] - reference_inertia_kgm2
    m = payload.mass_kg
    M = m_struct + m
    C = rotation("y", np.radians(payload.look_angle_deg))
    r = C @ np.array([0.0, 0.0, payload.cm_offset_m])
    shift = m * r / M
    reduced = m_struct * m / M
    parallel = reduced * (r @ r * np.eye(3) - np.outer(r, r))
    J = J_struct + np.diag(C @ np.diag(payload.inertia_kgm2) @ C.T + parallel)
    K = np.full(3, M / 4 * _TWO_PI**2)
    return {"mass.m3": f"{M!r} kg", "inertia.J3": _vector(J, "kg*m^2"),
            "geometry.R230": _vector(base["geometry.R230"] + shift, "m"),
            "geometry.RE30": _vector(base["geometry.RE30"] - shift, "m"),
            "interface_23.K_per_hz2": _vector(K, "N/m/Hz^2"),
            "interface_23.D_per_hz": _vector(2 * INTERFACE_DAMPING * K / _TWO_PI, "N*s/m/Hz"),
            **_rotational_interface("interface_23", J, payload.interface_hz)}
