"""Sizing: the least loop bandwidth and interface stiffness that meet a pointing requirement.

A *sizing problem* is a function ``build(bandwidth_hz, p) -> (plant, loop)``
that returns, for a design, a plant (``control.StateSpace`` with named
signals) and a :class:`design.loops.PointingLoop`; ``p`` is the dimensionless
factor on the stiffness of the compliant interface being sized (``p = 1`` the
reference interface; the caller converts it to N*m/rad and Hz). A crew-motion
type force profile drives three named plant inputs, the pointing error is the
Euclidean norm of named plant outputs (rad), and the requirement bounds its
peak or its windowed RPE (:mod:`design.metrics`). A design is *feasible*
when, in this order,

1. the closed loop is stable (eigenvalues of the closed-loop state matrix,
   the structural free eigenvalues at the origin discounted);
2. the error meets the requirement (exact FOH response,
   :func:`design.timeresponse.simulate_profile`);
3. every margin floor holds at every loop-break point (each channel broken at
   its actuator input and at its sensor output with the other channels
   closed, :func:`design.margins.loop_margins`): gain margin (two-sided: the
   smaller of the upward and downward gain factor that destabilises, dB),
   phase margin (deg) and balanced disk margin ``alpha``.

Method ("least stiffness, then least bandwidth"). In the (bandwidth,
stiffness) plane the feasible designs lie above the stiffness the requirement
needs, which falls as the bandwidth rises, and above the stiffness stability
and the margin floors need, which rises with it (a faster loop reaches further
into the interface mode; near neutral stability the error itself grows). The
least bandwidth ``f_min`` is found with the interface at the stiff end of its
range; the stiffness the requirement asks for there is ill-posed (near the
rigid limit the error barely depends on it). The answer is the design with the
least stiffness for which some bandwidth works, and the least bandwidth for
that stiffness: the least stiffness ``P(f)`` is scanned upward from ``f_min``
in steps of 25 % while it falls and its minimum refined by golden-section
search in log f (to ``3 rtol``); ties go to the least bandwidth. ``P(f)`` is a
one-dimensional search: a geometric sweep of the range that keeps the last failing sample (so the
answer is the least value above which every sampled value is feasible:
unstable bands inside the range are stepped over, not mistaken for the
answer), Brent's method on the constraint slack and geometric bisection to the
relative width ``rtol``; bandwidth searches stop at the first feasible sample
instead, because the feasible bandwidths can end inside the range (sensor and
actuator lags take the margins at high bandwidth). Margins cost far more than
an eigenvalue problem and a simulation, so a search first finds the
stability/requirement boundary and checks the margins there; only when they
fail does it search again, with all constraints, above that point. The
constraint that fails just below the answer on each axis is the *binding* one.
The answer's margins are recomputed by :func:`design.margins.loop_margins`.

Every answer is re-verified by :func:`reference_check`, which rebuilds the
closed loop with python-control (``feedback``, ``poles``,
``forced_response`` on a finer uniform grid), independent of the code that
searched, at the answer and 2 % below it in bandwidth and in stiffness.
Sensitivities ``d log(answer) / d log(parameter)`` of the caller's named
parameters follow from the implicit-function theorem on the constraints
active at the answer (their slack stays zero), with forward differences of
the slacks over a relative step ``step``; they are local derivatives under
the answer's binding constraints.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import control
import numpy as np
import scipy.optimize

from arcsec.design.constants import RAD_PER_ARCSEC
from arcsec.design.loops import (
    PointingLoop,
    closed_loop_matrices,
    free_eigenvalue_count,
    loop_transfer,
)
from arcsec.design.lti import spectral_abscissa
from arcsec.design.margins import loop_margins
from arcsec.design.metrics import pointing_metrics

Builder = Callable[[float, float], tuple[control.StateSpace, PointingLoop]]
METRICS = ("peak", "rpe")
STABILITY, REQUIREMENT = "stability", "requirement"
GAIN, PHASE, DISK = "gain margin", "phase margin", "disk margin"
RANGE_FLOOR = "none (feasible down to the search floor)"
METHOD = ("least stiffness over bandwidth, ties to the least bandwidth: least bandwidth with a "
          "stiff interface, then the least stiffness scanned up in bandwidth and minimised by "
          "golden section; sweep + Brent + bisection per search")


@dataclass(frozen=True)
class Disturbance:
    """A force profile on three named plant inputs; the error is the norm of ``error_outputs``.

    Attributes
    ----------
    profile : object
        A piecewise-linear force profile (N) as
        :func:`design.timeresponse.simulate_profile` takes it (``breakpoints()``,
        ``force(t)``, ``direction``, ``start_s``; e.g. the IPS crew-motion profile).
    inputs : tuple of 3 str
        The plant inputs the force drives, along ``profile.direction``.
    error_outputs : tuple of str
        The plant outputs (rad) whose Euclidean norm is the pointing error.
    t_end_s : float
        Length of the simulated record, s.
    dt_s : float
        Step of the simulated record, s.
    """

    profile: object
    inputs: tuple[str, str, str]
    error_outputs: tuple[str, ...]
    t_end_s: float = 30.0
    dt_s: float = 0.01


@dataclass(frozen=True)
class Requirement:
    """Bound ``limit_rad`` on the error's ``metric``: "peak", or "rpe" over ``window_s`` (s).

    Attributes
    ----------
    limit_rad : float
        The bound on the metric, rad (> 0; ``ValueError`` otherwise).
    metric : str
        ``"peak"`` (largest error norm) or ``"rpe"`` (relative pointing error,
        :mod:`design.metrics`); another value raises ``ValueError``.
    window_s : float
        The RPE window, s (used by ``"rpe"`` only).
    """

    limit_rad: float
    metric: str = "peak"
    window_s: float = 10.0

    def __post_init__(self):
        if self.metric not in METRICS:
            raise ValueError(f"metric must be one of {METRICS}, got {self.metric!r}")
        if not self.limit_rad > 0:
            raise ValueError(f"the requirement must be > 0 rad, got {self.limit_rad}")

    def value(self, t: np.ndarray, e: np.ndarray) -> float:
        """The metric (rad) of the error record ``e`` (N, k) on ``t`` (s).

        Parameters
        ----------
        t : numpy.ndarray
            Sample times, shape (N,), s.
        e : numpy.ndarray
            Error components, shape (N, k), rad; the error is their Euclidean norm per row.

        Returns
        -------
        float
            The peak norm or the RPE over ``window_s``, rad.
        """
        if self.metric == "peak":
            return float(np.max(np.linalg.norm(e, axis=1)))
        return pointing_metrics(t, e, self.window_s).rpe_rad

    def describe(self) -> str:
        """The requirement in words, e.g. ``"1 arcsec rpe over 10 s"``.

        Returns
        -------
        str
            The limit in arcsec, the metric and (RPE) the window in s.
        """
        text = f"{self.limit_rad / RAD_PER_ARCSEC:g} arcsec {self.metric}"
        return text + (f" over {self.window_s:g} s" if self.metric == "rpe" else "")


@dataclass(frozen=True)
class MarginFloors:
    """Margin floors (dB, deg, disk alpha) and the loop-break points they apply to.

    Attributes
    ----------
    gain_margin_db : float
        Least two-sided gain margin, dB.
    phase_margin_deg : float
        Least phase margin, deg.
    disk_margin : float
        Least balanced disk margin ``alpha`` (dimensionless).
    break_points : tuple of str
        Where each channel is broken: ``"actuator"`` (its actuator input) and/or
        ``"sensor"`` (its sensor output).
    """

    gain_margin_db: float = 6.0
    phase_margin_deg: float = 30.0
    disk_margin: float = 0.5
    break_points: tuple[str, ...] = ("actuator", "sensor")


@dataclass(frozen=True)
class SizingProblem:
    """What to size: the design builder, disturbance, requirement, search ranges and floors.

    Attributes
    ----------
    build : callable
        ``build(bandwidth_hz, p) -> (plant, loop)``: the plant
        (``control.StateSpace`` with named signals) and the
        :class:`design.loops.PointingLoop` of a design at loop bandwidth
        ``bandwidth_hz`` (Hz) and dimensionless interface stiffness factor ``p``.
    disturbance : Disturbance
        The force profile and the error outputs.
    requirement : Requirement
        The bound on the error.
    bandwidth_range_hz : tuple of 2 float
        The loop bandwidths searched, Hz.
    stiffness_range : tuple of 2 float or None
        The stiffness factors ``p`` searched (dimensionless); None when no
        compliant interface is sized (``build`` then ignores p).
    floors : MarginFloors or None
        The margin floors; None checks no margin.
    n_grid : int
        Samples of each search's geometric sweep.
    rtol : float
        Relative width to which each search is refined (dimensionless).
    """

    build: Builder
    disturbance: Disturbance
    requirement: Requirement
    bandwidth_range_hz: tuple[float, float]
    stiffness_range: tuple[float, float] | None = None
    floors: MarginFloors | None = field(default_factory=MarginFloors)
    n_grid: int = 8
    rtol: float = 2e-3

    @property
    def stiff_end(self) -> float:
        """The stiffest factor searched (the top of ``stiffness_range``; 1 when none)."""
        return self.stiffness_range[1] if self.stiffness_range else 1.0


@dataclass(frozen=True)
class Margins:
    """Worst margins over every channel and break point; ``rows`` one dict per loop break.

    Attributes
    ----------
    gain_margin_db : float
        Least two-sided gain margin over the loop breaks, dB.
    phase_margin_deg : float
        Least phase margin over the loop breaks, deg.
    disk_margin : float
        Least balanced disk margin ``alpha`` over the loop breaks (dimensionless).
    rows : tuple of dict
        One per loop break: ``break_point``, ``channel`` (the signal broken) and
        its ``gain_margin_db`` (dB), ``phase_margin_deg`` (deg) and ``disk_margin``.
    """

    gain_margin_db: float
    phase_margin_deg: float
    disk_margin: float
    rows: tuple[dict, ...]

    def failed(self, floors: MarginFloors) -> str | None:
        """The first floor that does not hold, or None.

        Parameters
        ----------
        floors : MarginFloors
            The floors (dB, deg, alpha), checked in that order.

        Returns
        -------
        str or None
            ``"gain margin"``, ``"phase margin"`` or ``"disk margin"``; None when all hold.
        """
        if not self.gain_margin_db >= floors.gain_margin_db:
            return GAIN
        if not self.phase_margin_deg >= floors.phase_margin_deg:
            return PHASE
        if not self.disk_margin >= floors.disk_margin:
            return DISK
        return None

    def to_dict(self) -> dict:
        """The margins as JSON-ready values.

        Returns
        -------
        dict
            ``gain_margin_db`` (dB), ``phase_margin_deg`` (deg), ``disk_margin`` and
            ``loop_breaks`` (the ``rows``).
        """
        return {"gain_margin_db": self.gain_margin_db, "phase_margin_deg": self.phase_margin_deg,
                "disk_margin": self.disk_margin, "loop_breaks": list(self.rows)}


def _grid_margins(plant: control.StateSpace, loop: PointingLoop,
                  n_rigid: int, n_log: int = 300) -> list[tuple[float, float, float]]:
    """Two-sided gain margin (dB), phase margin (deg) and balanced disk alpha per channel.

    The search's fast path, loop-at-a-time with each channel broken at its
    actuator: every channel's complementary sensitivity ``T_i`` from one
    reduction of the closed loop (:func:`design.loops.complementary_sensitivity`,
    :meth:`SisoResponse.with_io`), by the unrefined :meth:`SisoResponse.scan`
    (relative error near 1e-10, far below that of the interpolation), and
    ``L_i = T_i / (1 - T_i)``. The grid is :func:`frequency_grid` with ``n_log``
    log points on the poles of ``L_i`` (eigenvalues of the loop with channel i
    cut), its zeros (those of ``T_i``) and the closed-loop poles; gain and phase
    crossovers are interpolated linearly in log w between grid points, the disk
    margin is the largest grid value of ``|1/2 - T_i|`` refined by batched zooming
    (:func:`design.disk_margin.disk_peak`). The reported margins are
    :func:`loop_margins`' (exact crossings); the search re-checks its answer with them.
    """
    from arcsec.design.disk_margin import disk_peak
    from arcsec.design.freqresp import SisoResponse, frequency_grid
    from arcsec.design.loops import complementary_sensitivity
    from arcsec.design.lti import flexible_eigenvalues
    from arcsec.design.zeros import transmission_zeros

    A, B, C = complementary_sensitivity(plant, loop)
    first = SisoResponse((A, B[:, :1], C[:1], np.zeros((1, 1))))
    cl_poles = flexible_eigenvalues(first.poles, n_rigid, A)
    if not np.max(cl_poles.real, initial=-np.inf) < 0:
        return [(-math.inf, 0.0, 0.0)] * B.shape[1]
    rows = []
    for i in range(B.shape[1]):
        T = first.with_io(B[:, i], C[i])
        open_poles = np.linalg.eigvals(A + np.outer(B[:, i], C[i]))  # channel i cut
        w = frequency_grid(open_poles, transmission_zeros((A, B[:, [i]], C[[i]], np.zeros(
            (1, 1)))), cl_poles, n_log=n_log, origin_tol=first.origin_tol)
        Tw = T.scan(w)
        with np.errstate(divide="ignore", invalid="ignore"):  # T = 1 at a pole of L
            Lw = Tw / (1.0 - Tw)
        mag = np.abs(Lw)
        logm = np.log(np.where(mag > 0, mag, np.finfo(float).tiny))
        pm = math.inf
        for k in np.flatnonzero(np.sign(logm[:-1]) != np.sign(logm[1:])):
            t = logm[k] / (logm[k] - logm[k + 1])
            value = Lw[k] * (1 - t) + Lw[k + 1] * t
            pm = min(pm, abs(180.0 - abs(math.degrees(np.angle(value)))))
        im = Lw.imag
        crossed = []  # Re L where the Nyquist curve crosses the real axis
        for k in np.flatnonzero((np.sign(im[:-1]) != np.sign(im[1:])) & (Lw.real[:-1] < 0)):
            t = im[k] / (im[k] - im[k + 1])
            crossed.append(Lw[k].real * (1 - t) + Lw[k + 1].real * t)
        if np.min(np.abs(open_poles), initial=math.inf) > first.origin_tol:
            t0 = T.at(0.0)
            crossed.append((t0 / (1.0 - t0)).real)  # the real axis at w = 0
        # dB to the nearest phase crossover above or below |L| = 1, whichever is nearer
        gm = min((abs(20 * math.log10(-v)) for v in crossed if v < 0), default=math.inf)
        rows.append((gm, pm, 1.0 / disk_peak(T, w)))
    return rows


def margins_of(plant: control.StateSpace, loop: PointingLoop,
               break_points: Sequence[str] = ("actuator", "sensor"), *,
               full: bool = True) -> Margins:
    """Loop-at-a-time margins of every channel at every break point (dB, deg, alpha).

    Parameters
    ----------
    plant : control.StateSpace
        The plant, with named inputs and outputs.
    loop : PointingLoop
        The loop channels closed around it.
    break_points : sequence of str
        ``"actuator"`` and/or ``"sensor"``, as :attr:`MarginFloors.break_points`.
    full : bool
        True: :func:`design.margins.loop_margins` per loop break (the reported
        margins). False: the search's fast path, :func:`_grid_margins`, at the
        first break point only: a channel broken at its sensor output, the others
        closed, has the same scalar loop transfer as at its actuator input (the
        same loop read at another point; ``tests/test_sizing.py`` checks it), so
        the search does not compute it twice.

    Returns
    -------
    Margins
        The worst margins (dB, deg, alpha) and one row per loop break.
    """
    n_free = free_eigenvalue_count(plant, loop)
    rows = []
    fast = None if full else _grid_margins(plant, loop, n_free)
    for at in (break_points if full else break_points[:1]):
        for i, channel in enumerate(loop.channels):
            if full:
                m = loop_margins(loop_transfer(plant, loop, at, i), n_rigid=n_free,
                                 allow_unstable=True)
                gm = min(m.gain_margin_db, -m.lower_gain_margin_db)
                pm, alpha = abs(m.phase_margin_deg), m.disk.alpha
            else:
                gm, pm, alpha = fast[i]
            rows.append({"break_point": at, "channel": channel.actuator_input
                         if at == "actuator" else channel.sensor_output,
                         "gain_margin_db": float(gm), "phase_margin_deg": float(pm),
                         "disk_margin": float(alpha)})
    return Margins(min(r["gain_margin_db"] for r in rows),
                   min(r["phase_margin_deg"] for r in rows),
                   min(r["disk_margin"] for r in rows), tuple(rows))


@dataclass(frozen=True)
class Evaluation:
    """One design: stability, error (rad; inf if unstable), margins if checked, first failure.

    Attributes
    ----------
    bandwidth_hz : float
        Loop bandwidth, Hz.
    stiffness : float
        Interface stiffness factor ``p`` (dimensionless).
    abscissa_per_s : float
        Spectral abscissa of the closed loop (free eigenvalues discounted), 1/s.
    error_rad : float
        The requirement's metric of the error, rad; inf when unstable.
    margins : Margins or None
        The margins, when checked (stable, requirement met, floors set).
    failed : str or None
        The first constraint that fails (``"stability"``, ``"requirement"``, a
        margin name), None when feasible.
    """

    bandwidth_hz: float
    stiffness: float
    abscissa_per_s: float
    error_rad: float
    margins: Margins | None
    failed: str | None

    @property
    def feasible(self) -> bool:
        """True when no constraint checked fails."""
        return self.failed is None

    def slack(self, problem: SizingProblem) -> float:
        """Signed distance to the constraints checked: >= 0 feasible, < 0 not.

        Continuous where one constraint decides.

        Parameters
        ----------
        problem : SizingProblem
            The problem evaluated (its requirement and floors).

        Returns
        -------
        float
            Dimensionless. Unstable: -1 less the abscissa (in 1/s, capped at 1e6);
            requirement: ``log(limit/error)``; margins: the smallest of
            ``(gm - floor)/6 dB``, ``(pm - floor)/30 deg`` and ``(alpha - floor)/0.5``.
        """
        if self.failed == STABILITY:
            return -1.0 - min(self.abscissa_per_s, 1e6)
        req = math.log(problem.requirement.limit_rad / self.error_rad)
        if self.failed == REQUIREMENT or self.margins is None:
            return req
        f, m = problem.floors, self.margins
        return min((m.gain_margin_db - f.gain_margin_db) / 6.0,
                   (m.phase_margin_deg - f.phase_margin_deg) / 30.0,
                   (m.disk_margin - f.disk_margin) / 0.5)


def evaluate(problem: SizingProblem, bandwidth_hz: float, stiffness: float,
             with_margins: bool = True, full: bool = False) -> Evaluation:
    """Stability, requirement and (when ``with_margins`` and floors are set) margins of a design.

    Parameters
    ----------
    problem : SizingProblem
        The problem (builder, disturbance, requirement, floors).
    bandwidth_hz : float
        Loop bandwidth, Hz.
    stiffness : float
        Interface stiffness factor ``p`` (dimensionless).
    with_margins : bool
        Check the margin floors (only when stable and the requirement is met).
    full : bool
        As :func:`margins_of`: the reported :func:`design.margins.loop_margins`
        instead of the search's fast grid path.

    Returns
    -------
    Evaluation
        Abscissa (1/s), error (rad), margins if checked and the first failure.
    """
    plant, loop = problem.build(bandwidth_hz, stiffness)
    A, B, C, D = closed_loop_matrices(plant, loop)
    abscissa = spectral_abscissa(A, free_eigenvalue_count(plant, loop))
    if not abscissa < 0:
        return Evaluation(bandwidth_hz, stiffness, abscissa, math.inf, None, STABILITY)
    dist = problem.disturbance
    outputs = list(plant.output_labels)
    rows = [outputs.index(name) for name in dist.error_outputs]
    inputs = [list(plant.input_labels).index(name) for name in dist.inputs]
    from arcsec.design.timeresponse import simulate_profile

    r = simulate_profile((A, B, C[rows], D[rows]), dist.profile, dist.t_end_s, dist.dt_s, inputs)
    error = problem.requirement.value(r.t, r.y)
    failed = None if error <= problem.requirement.limit_rad else REQUIREMENT
    margins = None
    if failed is None and with_margins and problem.floors is not None:
        margins = margins_of(plant, loop, problem.floors.break_points, full=full)
        failed = margins.failed(problem.floors)
    return Evaluation(bandwidth_hz, stiffness, abscissa, error, margins, failed)


@dataclass(frozen=True)
class Boundary:
    """A one-dimensional search: least feasible ``value`` and what fails just below it.

    Attributes
    ----------
    value : float
        The least feasible value, in the searched axis' unit (Hz for a bandwidth,
        dimensionless for a stiffness factor); inf when even the top of the range
        fails, the range floor when the whole sampled range is feasible.
    at : Evaluation or None
        The evaluation at ``value``; None when ``value`` is inf.
    below : Evaluation or None
        The failing evaluation just below ``value`` (the one at the top of the
        range when ``value`` is inf); None when the whole sampled range is feasible.
    samples : tuple of (float, str or None)
        Every evaluation of the search as ``(x, failed)``, in order.
    """

    value: float
    at: Evaluation | None
    below: Evaluation | None
    samples: tuple[tuple[float, str | None], ...]

    @property
    def binding(self) -> str:
        """The constraint that fails just below ``value`` (or that the range floor was reached)."""
        if self.below is None:
            return RANGE_FLOOR
        return self.below.failed

    @property
    def evaluations(self) -> int:
        """The number of designs the search evaluated."""
        return len(self.samples)


def _threshold(ev: Callable[[float], Evaluation], problem: SizingProblem, lo: float,
               hi: float, n_grid: int, first: bool = False) -> Boundary:
    """Least x in [lo, hi] above which every sample is feasible (``first``: least feasible x).

    A geometric sweep keeps the last failing sample (``first``: the sample below
    the first feasible one, for a feasible set that may end inside the range, as
    the bandwidth's does when lags eat the margins); Brent's method on the
    evaluation's slack in log x (:meth:`Evaluation.slack`, a sign change over
    the bracket) then shrinks the bracket, and geometric bisection finishes it
    to the relative width ``problem.rtol`` if Brent's last samples did not.
    """
    samples, seen = [], {}

    def run(x):
        e = ev(float(x))
        samples.append((float(x), e.failed))
        seen[float(x)] = e
        return e

    grid = np.geomspace(lo, hi, max(n_grid, 2))
    if first:
        evals = []
        for x in grid:
            evals.append(run(x))
            if evals[-1].feasible:
                break
        if not evals[-1].feasible:
            return Boundary(math.inf, None, evals[-1], tuple(samples))
        i = len(evals) - 2
    else:
        evals = [run(x) for x in grid]
        if not evals[-1].feasible:
            return Boundary(math.inf, None, evals[-1], tuple(samples))
        failing = [i for i, e in enumerate(evals) if not e.feasible]
        i = failing[-1] if failing else -1
    if i < 0:
        return Boundary(float(grid[0]), evals[0], None, tuple(samples))
    a, b = grid[i], grid[i + 1]
    below, at = evals[i], evals[i + 1]
    try:
        scipy.optimize.brentq(lambda u: run(math.exp(u)).slack(problem), math.log(a),
                              math.log(b), xtol=0.5 * problem.rtol, maxiter=40)
    except (ValueError, RuntimeError):
        pass  # no sign change of the slack (several constraints switch): bisection alone
    for x in sorted((x for x in seen if a < x < b), reverse=True):
        if not seen[x].feasible:
            a, below = x, seen[x]
            break
        b, at = x, seen[x]
    while b / a > 1 + problem.rtol:
        mid = math.sqrt(a * b)
        e = run(mid)
        if e.feasible:
            b, at = mid, e
        else:
            a, below = mid, e
    return Boundary(float(b), at, below, tuple(samples))


def _boundary(ev: Callable[[float, bool], Evaluation], lo: float, hi: float,
              problem: SizingProblem, margins: bool, least: bool = False) -> Boundary:
    """Stability/requirement boundary, then (if ``margins``) the margin floors above it.

    ``least``: the least feasible value (:func:`_threshold` with ``first``).
    """
    first = _threshold(lambda x: ev(x, False), problem, lo, hi, problem.n_grid, least)
    if not margins or problem.floors is None or not math.isfinite(first.value):
        return first
    at = ev(first.value, True)
    if at.feasible:
        return replace(first, at=at)
    second = _threshold(lambda x: ev(x, True), problem, first.value, hi, problem.n_grid, least)
    return replace(second, samples=first.samples + second.samples)


@dataclass(frozen=True)
class CheckPoint:
    """One design re-checked by the python-control route (error in rad, abscissa in 1/s).

    Attributes
    ----------
    label : str
        What the design is (``"answer"``, ``"bandwidth 2 % below"``, ...).
    bandwidth_hz : float
        Loop bandwidth, Hz.
    stiffness : float
        Interface stiffness factor ``p`` (dimensionless).
    stable : bool
        The closed-loop poles (free ones discounted) are in the open left half-plane.
    abscissa_per_s : float
        Largest real part of those poles, 1/s.
    error_rad : float
        The requirement's metric from ``control.forced_response``, rad; inf when unstable.
    meets_requirement : bool
        ``error_rad`` is within the limit (within the check's tolerance).
    margin_failed : str or None
        The margin floor that fails, None when none fails or margins were not checked.
    """

    label: str
    bandwidth_hz: float
    stiffness: float
    stable: bool
    abscissa_per_s: float
    error_rad: float
    meets_requirement: bool
    margin_failed: str | None

    @property
    def fails(self) -> bool:
        """True when unstable, over the requirement or below a margin floor."""
        return not (self.stable and self.meets_requirement) or self.margin_failed is not None

    def to_dict(self) -> dict:
        """The check as JSON-ready values.

        Returns
        -------
        dict
            The attributes, with ``stiffness_factor`` (dimensionless), ``error_arcsec``
            (arcsec) instead of rad, ``margin_failed`` ``""`` for None, and ``fails``.
        """
        return {"label": self.label, "bandwidth_hz": self.bandwidth_hz,
                "stiffness_factor": self.stiffness, "stable": self.stable,
                "abscissa_per_s": self.abscissa_per_s,
                "error_arcsec": self.error_rad / RAD_PER_ARCSEC,
                "meets_requirement": self.meets_requirement,
                "margin_failed": self.margin_failed or "", "fails": self.fails}


def reference_closed_loop(plant: control.StateSpace, loop: PointingLoop) -> control.StateSpace:
    """Closed loop by python-control: ``feedback(plant, K)`` with K the channels' chains.

    K maps every plant output to every plant input (zero outside the loop
    channels), so the result keeps every plant input and output.

    Parameters
    ----------
    plant : control.StateSpace
        The plant, with named inputs and outputs (SI units).
    loop : PointingLoop
        The channels: each one's controller chain from its sensor output to its
        actuator input.

    Returns
    -------
    control.StateSpace
        The closed loop, with the plant's inputs and outputs in its order.
    """
    chains = control.append(*[control.ss(*c.chain()) for c in loop.channels])
    outs, ins = list(plant.output_labels), list(plant.input_labels)
    sel_y = np.zeros((len(loop.channels), len(outs)))
    sel_u = np.zeros((len(ins), len(loop.channels)))
    for i, c in enumerate(loop.channels):
        sel_y[i, outs.index(c.sensor_output)] = 1.0
        sel_u[ins.index(c.actuator_input), i] = 1.0
    K = control.ss(chains.A, chains.B @ sel_y, sel_u @ chains.C, sel_u @ chains.D @ sel_y)
    return control.feedback(plant, K, sign=-1)


def reference_error(problem: SizingProblem, plant: control.StateSpace,
                    closed: control.StateSpace, oversample: int = 10) -> float:
    """Requirement metric (rad) from ``control.forced_response`` on a uniform grid.

    The force is sampled on the grid (its jumps fall between samples, a difference
    of order the step from the exact response).

    Parameters
    ----------
    problem : SizingProblem
        The problem (its disturbance and requirement).
    plant : control.StateSpace
        The open-loop plant, for its input and output names.
    closed : control.StateSpace
        The closed loop, with the inputs and outputs of ``plant`` in its order
        (as :func:`reference_closed_loop` returns it).
    oversample : int
        The grid step is ``dt_s / oversample`` (s); the metric is read every
        ``oversample`` samples, on the ``dt_s`` grid.

    Returns
    -------
    float
        The requirement's metric of the error, rad.
    """
    dist = problem.disturbance
    ins, outs = list(plant.input_labels), list(plant.output_labels)
    cols = [ins.index(n) for n in dist.inputs]
    rows = [outs.index(n) for n in dist.error_outputs]
    sub = control.ss(closed.A, closed.B[:, cols], closed.C[rows], closed.D[np.ix_(rows, cols)])
    step = dist.dt_s / oversample
    t = np.arange(int(round(dist.t_end_s / step)) + 1) * step
    u = np.outer(np.asarray(dist.profile.direction), dist.profile.force(t))
    y = np.atleast_2d(control.forced_response(sub, T=t, U=u).outputs)
    keep = slice(None, None, oversample)
    return problem.requirement.value(t[keep], y.T[keep])


def reference_check(problem: SizingProblem, label: str, bandwidth_hz: float, stiffness: float,
                    margins: bool, tolerance: float = 2e-3) -> CheckPoint:
    """Re-check a design by python-control: poles, forced response, and margins if asked.

    Parameters
    ----------
    problem : SizingProblem
        The problem (builder, disturbance, requirement, floors).
    label : str
        What the design is, as :attr:`CheckPoint.label`.
    bandwidth_hz : float
        Loop bandwidth, Hz.
    stiffness : float
        Interface stiffness factor ``p`` (dimensionless).
    margins : bool
        Check the margin floors too (when stable and floors are set), with
        :func:`margins_of`'s grid path: the check is that the design 2 % below
        the answer fails its margin floor.
    tolerance : float
        Relative tolerance (dimensionless) within which the requirement counts as
        met: the resolution of the finer uniform grid against the exact response.

    Returns
    -------
    CheckPoint
        Stability, abscissa (1/s), error (rad), requirement and margin verdicts.
    """
    plant, loop = problem.build(bandwidth_hz, stiffness)
    closed = reference_closed_loop(plant, loop)
    poles = np.asarray(control.poles(closed))
    n_free = free_eigenvalue_count(plant, loop)
    flexible = poles[np.argsort(np.abs(poles))][n_free:]
    abscissa = float(np.max(flexible.real))
    stable = abscissa < 0
    error = reference_error(problem, plant, closed) if stable else math.inf
    meets = error <= problem.requirement.limit_rad * (1 + tolerance)
    failed = None
    if margins and stable and problem.floors is not None:
        failed = margins_of(plant, loop, problem.floors.break_points,
                            full=False).failed(problem.floors)
    return CheckPoint(label, bandwidth_hz, stiffness, bool(stable), abscissa, error, bool(meets),
                      failed)


@dataclass(frozen=True)
class Verification:
    """The answer and the designs 2 % below it, each re-checked; ``confirmed`` when consistent.

    Attributes
    ----------
    points : tuple of CheckPoint
        The answer, then each axis' design 2 % below it (axes sized down to the
        search floor have none).
    confirmed : bool
        The answer passes and every design 2 % below fails.
    note : str
        What was found, in words.
    """

    points: tuple[CheckPoint, ...]
    confirmed: bool
    note: str

    def to_dict(self) -> dict:
        """The verification as JSON-ready values.

        Returns
        -------
        dict
            ``confirmed``, ``note`` and ``points`` (each :meth:`CheckPoint.to_dict`).
        """
        return {"confirmed": self.confirmed, "note": self.note,
                "points": [p.to_dict() for p in self.points]}


@dataclass(frozen=True)
class SizingResult:
    """The sized design and how it was found; see the module docstring.

    Attributes
    ----------
    bandwidth_hz : float
        The sized loop bandwidth, Hz; inf when no design in the ranges is feasible.
    stiffness : float
        The sized interface stiffness factor ``p`` (dimensionless); inf when
        infeasible, nan when no interface is sized.
    feasible : bool
        A design in the ranges meets every constraint.
    bandwidth_binding, stiffness_binding : str
        Per axis, the constraint that fails just below the answer (or why none does).
    error_rad : float
        The requirement's metric at the answer, rad.
    margins : Margins or None
        The answer's margins by :func:`design.margins.loop_margins` (dB, deg, alpha).
    method : str
        The search method, in words.
    requirement : Requirement
        The requirement sized for.
    verification : Verification or None
        The python-control re-check; None when not asked or infeasible.
    sensitivities : dict of str to dict of str to float
        ``parameter -> {"bandwidth": d log f / d log x, "stiffness": d log p / d log x}``
        (dimensionless).
    evaluations : int
        Designs built during the sizing.
    seconds : float
        Wall-clock time of the sizing, s.
    infeasible_reason : str
        Why no design is feasible; empty when one is.
    """

    bandwidth_hz: float
    stiffness: float
    feasible: bool
    bandwidth_binding: str
    stiffness_binding: str
    error_rad: float
    margins: Margins | None
    method: str
    requirement: Requirement
    verification: Verification | None
    sensitivities: dict[str, dict[str, float]]
    evaluations: int
    seconds: float
    infeasible_reason: str = ""

    def to_dict(self) -> dict:
        """The result as JSON-ready values (without the wall-clock time, for determinism).

        Returns
        -------
        dict
            The attributes, with ``stiffness_factor`` (dimensionless), ``error_arcsec``
            (arcsec) instead of rad, the requirement described in words and the
            margins and verification as their ``to_dict``.
        """
        return {"bandwidth_hz": self.bandwidth_hz, "stiffness_factor": self.stiffness,
                "feasible": self.feasible, "bandwidth_binding": self.bandwidth_binding,
                "stiffness_binding": self.stiffness_binding,
                "error_arcsec": self.error_rad / RAD_PER_ARCSEC,
                "requirement": self.requirement.describe(),
                "margins": self.margins.to_dict() if self.margins else None,
                "method": self.method,
                "verification": self.verification.to_dict() if self.verification else None,
                "sensitivities": self.sensitivities, "evaluations": self.evaluations,
                "infeasible_reason": self.infeasible_reason}


@dataclass(frozen=True)
class _Point:
    """A sized design and, per axis, the search that fixed it (None: not sized)."""

    bandwidth_hz: float
    stiffness: float
    bandwidth: Boundary
    stiffness_search: Boundary | None
    bandwidth_binding: str
    bandwidth_at_floor: bool


def _stiffness_search(problem: SizingProblem, f: float, near: float | None = None,
                      spread: float = 1.2) -> Boundary:
    """Least stiffness meeting every constraint at bandwidth ``f``; ``near`` searches a
    bracket ``[near/spread, near*spread]`` first (falling back to the whole range)."""
    def ev(q, m):
        return evaluate(problem, f, q, m)

    rng = problem.stiffness_range
    if near is not None:
        lo, hi = max(rng[0], near / spread), min(rng[1], near * spread)
        b = _boundary(ev, lo, hi, replace(problem, n_grid=3), True)
        if math.isfinite(b.value) and (b.below is not None or lo <= rng[0]):
            return b
    return _boundary(ev, *rng, problem, True)


def _solve(problem: SizingProblem) -> _Point:
    """The least-stiffness design (module docstring): ``f_min``, scan, golden section, tie-break."""
    top = problem.stiff_end
    bw = _boundary(lambda f, m: evaluate(problem, f, top, m), *problem.bandwidth_range_hz,
                   problem, True, least=True)
    if not math.isfinite(bw.value) or problem.stiffness_range is None:
        return _Point(bw.value, math.nan, bw, None, bw.binding, bw.below is None)
    f_top = problem.bandwidth_range_hz[1]
    cache: dict[float, Boundary] = {}

    def least(f: float, near: float | None) -> float:
        if f not in cache:
            cache[f] = _stiffness_search(problem, f, near)
        v = cache[f].value
        return math.log(v) if math.isfinite(v) else math.inf

    # scan up from f_min in steps of 25 % while the least stiffness falls
    fs = [bw.value]
    values = [least(fs[0], None)]
    while fs[-1] < f_top:
        fs.append(min(f_top, fs[-1] * 1.25))
        near = cache[fs[-2]].value if math.isfinite(values[-1]) else None
        values.append(least(fs[-1], near))
        if values[-1] > values[-2] or (values[-1] == values[-2] and math.isfinite(values[-1])):
            break
    i = int(np.argmin(values))
    if math.isfinite(values[i]) and 0 < i < len(fs) - 1:
        # golden section on log f in the bracket around the smallest sample
        lo, hi = math.log(fs[i - 1]), math.log(fs[i + 1])
        g = (math.sqrt(5) - 1) / 2
        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        near = cache[fs[i]].value
        v1, v2 = least(math.exp(x1), near), least(math.exp(x2), near)
        while hi - lo > math.log1p(3 * problem.rtol):
            if v1 <= v2:
                hi, x2, v2 = x2, x1, v1
                x1 = hi - g * (hi - lo)
                v1 = least(math.exp(x1), near)
            else:
                lo, x1, v1 = x1, x2, v2
                x2 = lo + g * (hi - lo)
                v2 = least(math.exp(x2), near)
    f_best = min(cache, key=lambda f: (cache[f].value, f))
    best = cache[f_best]
    if f_best == bw.value or not math.isfinite(best.value):
        return _Point(f_best, best.value, bw, best, bw.binding, bw.below is None)
    # what fails a little below the optimum's bandwidth at its stiffness
    below = evaluate(problem, f_best / (1 + 2 * problem.rtol), best.value, True)
    return _Point(f_best, best.value, bw, best, below.failed or "none (flat optimum)", False)


def _uses_margins(binding: str) -> bool:
    return binding in (GAIN, PHASE, DISK)


def constraint_slack(problem: SizingProblem, e: Evaluation, name: str) -> float:
    """Slack of one named constraint at an evaluation (the scales of :meth:`Evaluation.slack`).

    Parameters
    ----------
    problem : SizingProblem
        The problem (its requirement and floors).
    e : Evaluation
        The design evaluated.
    name : str
        The constraint: ``"stability"``, ``"requirement"``, ``"gain margin"``,
        ``"phase margin"`` or ``"disk margin"``.

    Returns
    -------
    float
        Dimensionless, >= 0 when the constraint holds: stability, minus the
        abscissa (1/s); requirement, ``log(limit/error)``; margins as
        :meth:`Evaluation.slack`. -inf when the quantity was not computed.
    """
    if name == STABILITY:
        return -e.abscissa_per_s
    if name == REQUIREMENT:
        return (math.log(problem.requirement.limit_rad / e.error_rad)
                if math.isfinite(e.error_rad) else -math.inf)
    f, m = problem.floors, e.margins
    if m is None:  # unstable or the requirement failed first: no margins computed
        return -math.inf
    return {GAIN: (m.gain_margin_db - f.gain_margin_db) / 6.0,
            PHASE: (m.phase_margin_deg - f.phase_margin_deg) / 30.0,
            DISK: (m.disk_margin - f.disk_margin) / 0.5}[name]


def _sensitivities(problem: SizingProblem, point: _Point,
                   problems: Mapping[str, Callable[[float], SizingProblem]],
                   step: float) -> dict[str, dict[str, float]]:
    """d log(answer)/d log(parameter) by the implicit-function theorem on the active constraints.

    The bandwidth's binding constraint g_f and (when the stiffness is sized and
    not at its floor) the stiffness's g_p stay at zero slack: ``J d(log f, log p)
    = -dg/d log theta``, with ``J`` and ``dg/d log theta`` from forward
    differences over ``log(1 + step)`` (the bandwidth stepped down, the
    stiffness up, so that neither step leaves the stable side of the answer).
    """
    f, p = point.bandwidth_hz, point.stiffness
    sized_p = point.stiffness_search is not None
    p_eval = p if sized_p else problem.stiff_end
    active = []  # (constraint, which axis)
    if not point.bandwidth_at_floor:
        active.append(point.bandwidth_binding)
    if sized_p and point.stiffness_search.below is not None:
        active.append(point.stiffness_search.binding)
    h = math.log1p(step)

    def g(prob, ff, pp):
        e = evaluate(prob, ff, pp, True)
        if e.margins is None and e.failed == REQUIREMENT and prob.floors is not None:
            plant, loop = prob.build(ff, pp)  # the margins too, though the requirement fails
            e = replace(e, margins=margins_of(plant, loop, prob.floors.break_points,
                                              full=False))
        return np.array([constraint_slack(prob, e, c) for c in active])

    out = {name: {"bandwidth": 0.0, **({"stiffness": 0.0} if sized_p else {})}
           for name in problems}
    if not active or not problems:
        return out
    envelope = len(active) == 2 and active[0] == active[1]
    if envelope:  # one constraint sets both at a smooth least stiffness: dp from it, f flat
        active = active[1:]
    g0 = g(problem, f, p_eval)
    # bandwidth differences downward, stiffness upward: towards the stable side of both
    cols = [(g0 - g(problem, f / (1 + step), p_eval)) / h]
    if len(active) == 2:
        cols.append((g(problem, f, p_eval * (1 + step)) - g0) / h)
    J = np.column_stack(cols)
    if envelope:
        J = ((g(problem, f, p_eval * (1 + step)) - g0) / h)[:, None]
    for name, problem_of in problems.items():
        moved = problem_of(1 + step)
        dg = (g(moved, f, p_eval) - g0) / h
        d = -np.linalg.solve(J, dg) if len(active) == 2 else np.array([-dg[0] / J[0, 0]])
        if len(active) == 2:
            out[name] = {"bandwidth": float(d[0]), "stiffness": float(d[1])}
        elif envelope:
            out[name] = {"bandwidth": 0.0, "stiffness": float(d[0])}
        elif point.bandwidth_at_floor:  # only the stiffness constraint is active
            dp = -dg[0] / ((g(problem, f, p_eval * (1 + step)) - g0)[0] / h)
            out[name] = {"bandwidth": 0.0, "stiffness": float(dp)}
        else:
            out[name]["bandwidth"] = float(d[0])
    return out


def _verify(problem: SizingProblem, point: _Point, below: float = 0.02) -> Verification:
    f = point.bandwidth_hz
    p = point.stiffness if point.stiffness_search is not None else problem.stiff_end
    pts = [reference_check(problem, "answer", f, p, margins=False)]
    checks = [("bandwidth", point.bandwidth_binding, point.bandwidth_at_floor,
               (f * (1 - below), p))]
    if point.stiffness_search is not None:
        checks.append(("stiffness", point.stiffness_search.binding,
                       point.stiffness_search.below is None, (f, p * (1 - below))))
    notes, ok = [], not pts[0].fails  # the answer's margins: loop_margins in size()
    if not ok:
        notes.append("the answer fails the python-control re-check")
    for name, binding, at_floor, design in checks:
        if at_floor:
            notes.append(f"{name}: feasible down to the search floor, so 2 % below is not a "
                         "boundary check")
            continue
        cp = reference_check(problem, f"{name} 2 % below", *design,
                             margins=_uses_margins(binding))
        pts.append(cp)
        if not cp.fails:
            ok = False
            notes.append(f"{name} 2 % below still meets every constraint re-checked")
    return Verification(tuple(pts), ok, "; ".join(notes) or "answer meets every constraint; "
                        "2 % below fails")


class _Counted:
    """``problem.build`` counting its calls (one per evaluated design)."""

    def __init__(self, build: Builder):
        self.build, self.calls = build, 0

    def __call__(self, bandwidth_hz: float, stiffness: float):
        self.calls += 1
        return self.build(bandwidth_hz, stiffness)


def _infeasible(problem: SizingProblem, point: _Point, counted: _Counted,
                start: float) -> SizingResult:
    if not math.isfinite(point.bandwidth_hz):
        top, axis = point.bandwidth.below, "bandwidth"
        lo, hi = problem.bandwidth_range_hz
        where = f"no bandwidth in {lo:g}-{hi:g} Hz"
    else:
        top, axis = point.stiffness_search.below, "stiffness"
        lo, hi = problem.stiffness_range
        where = (f"no interface stiffness factor in {lo:.3g}-{hi:.3g} at "
                 f"{point.bandwidth_hz:.4g} Hz")
    reason = (f"{where} meets every constraint: at the top of the range, {top.failed} fails"
              + (f" (error {top.error_rad / RAD_PER_ARCSEC:.3g} arcsec)"
                 if math.isfinite(top.error_rad) else ""))
    return SizingResult(math.inf, math.inf, False, top.failed if axis == "bandwidth" else
                        "not sized", top.failed if axis == "stiffness" else "not sized",
                        top.error_rad, top.margins, METHOD, problem.requirement, None, {},
                        counted.calls, time.perf_counter() - start, reason)


def size(problem: SizingProblem,
         sensitivities: Mapping[str, Callable[[float], SizingProblem]] | None = None,
         step: float = 0.02, verify: bool = True) -> SizingResult:
    """Size ``problem``: least stiffness, then least bandwidth (module docstring).

    Parameters
    ----------
    problem : SizingProblem
        What to size.
    sensitivities : mapping of str to callable, optional
        Parameter name -> function giving the problem with that parameter
        multiplied by its (dimensionless) argument; None computes none.
    step : float
        Relative step (dimensionless) of the forward differences of the sensitivities.
    verify : bool
        Re-check the answer and the designs 2 % below it with :func:`reference_check`.

    Returns
    -------
    SizingResult
        The design point (Hz, stiffness factor), binding constraints, error (rad),
        margins, verification and sensitivities; or why no design is feasible.
    """
    start = time.perf_counter()
    counted = _Counted(problem.build)
    problem = replace(problem, build=counted)
    point = _solve(problem)
    f, p = point.bandwidth_hz, point.stiffness
    sized_p = point.stiffness_search is not None
    if not (math.isfinite(f) and (not sized_p or math.isfinite(p))):
        return _infeasible(problem, point, counted, start)
    p_eval = p if sized_p else problem.stiff_end
    answer = evaluate(problem, f, p_eval, True, full=True)
    for _ in range(50):  # the grid margins of the search can differ slightly from the exact
        if answer.feasible:
            break
        if answer.failed == REQUIREMENT or not sized_p:
            f *= 1 + problem.rtol
        else:
            p_eval *= 1 + problem.rtol
        answer = evaluate(problem, f, p_eval, True, full=True)
    point = replace(point, bandwidth_hz=f, stiffness=p_eval if sized_p else math.nan)
    sens = _sensitivities(problem, point, sensitivities or {}, step)
    return SizingResult(
        f, point.stiffness, True, point.bandwidth_binding,
        point.stiffness_search.binding if sized_p else "no compliant interface sized",
        answer.error_rad, answer.margins, METHOD, problem.requirement,
        _verify(problem, point) if verify else None, sens, counted.calls,
        time.perf_counter() - start)


@dataclass(frozen=True)
class TradePoint:
    """Least stiffness meeting every constraint at a given bandwidth, and the error there.

    Attributes
    ----------
    bandwidth_hz : float
        The loop bandwidth, Hz.
    stiffness : float
        The least interface stiffness factor ``p`` (dimensionless); inf when none
        in the range is feasible.
    binding : str
        The constraint that fails just below it (at the top of the range when inf).
    error_rad : float
        The requirement's metric there, rad; inf when infeasible.
    """

    bandwidth_hz: float
    stiffness: float
    binding: str
    error_rad: float


def stiffness_at(problem: SizingProblem, bandwidth_hz: float) -> TradePoint:
    """The least stiffness at a fixed bandwidth (a point of the trade curve).

    Parameters
    ----------
    problem : SizingProblem
        The problem; its ``stiffness_range`` must be set.
    bandwidth_hz : float
        The loop bandwidth, Hz.

    Returns
    -------
    TradePoint
        The least stiffness factor, its binding constraint and the error (rad).
    """
    b = _stiffness_search(problem, bandwidth_hz)
    if not math.isfinite(b.value):
        return TradePoint(bandwidth_hz, math.inf, b.below.failed, math.inf)
    return TradePoint(bandwidth_hz, b.value, b.binding, b.at.error_rad)
