"""Pointing error from white sensor and actuator noise: covariance, metric filter, Monte Carlo.

Convention (kept throughout): a white noise ``n(t)`` of level ``a`` has the
correlation ``E[n(t) n(s)] = a^2 delta(t - s)``, i.e. ``a^2`` is its **two-sided**
power spectral density per Hz (``a`` its two-sided amplitude spectral density);
the one-sided ASD is ``sqrt(2) a``. For a rate noise this ``a`` is the angle
random walk coefficient N: the integrated angle has variance ``N^2 t`` (rad^2
for N in rad/sqrt(s)). The functions here take systems driven by **unit**
white noise, ``x' = A x + B w``, ``y = C x``, ``E[w w'] = I delta``; a level
``a`` scales an output covariance by ``a^2`` (covariances are linear in each
PSD, so independent sources add).

Noise in a pointing loop (:func:`loop_noise_inputs`): a rate error (rad/s)
added at each channel's gyro input (the gyro dynamics filter it like the true
rate, as they do a real gyro's output noise) and a torque (N*m) added at each
channel's actuator output, the plant torque input. An angle white noise of a
rate-integrating gyro (readout, quantisation; rad/sqrt(Hz)) is the rate noise
``d/dt`` of it: :func:`differentiated_input` turns ``(A, B, C)`` into the
response to ``n`` when ``B n'`` drives the state.

Covariance (:func:`output_covariance`): ``A X + X A' + B B' = 0`` needs a
stable ``A``. A pointing loop closed on rate gyros has eigenvalues exactly at
the origin (integrated-rate offsets, conserved momenta), so ``A`` is split
into ``diag(F, R)`` (ordered real Schur form and a Sylvester solve, as the
free-mode split of :mod:`design.timeresponse`): the stable part ``R`` gets the
Lyapunov equation, and the Markov parameters ``C_f F^k B_f`` of the free part
decide from structure whether it is excited and observed. If it is, the
output is not stationary: a random walk (variance growing like ``D t``, the
diffusion ``D`` = ``C_f B_f B_f' C_f'``) or faster. Then the honest APE is the
covariance after a stated time from rest (:func:`covariance_after`).

RPE (relative performance error, ECSS) here is ``e(t)`` minus its mean over
the **trailing** window ``[t - T, t]``, the metric filter
``F(s) = 1 - (1 - exp(-sT))/(sT)``. :func:`rpe_filter` realises it from the
[n/n] Pade approximant of ``exp(-sT)``; order 2 is the ESA pointing
handbook's ``((sT)^2 + 6 sT)/((sT)^2 + 6 sT + 12)``. Its zero at the origin
cancels one random-walk integrator, so the RPE of a random walk is finite.
Accuracy against the exact filter (:func:`rpe_filter_response`): the exact
``|F|`` has sinc ripples that a rational filter cannot follow far; the
largest error of ``|F|`` is 30 % at ``f T = 1.2`` for order 2 (above 1 % for
``0.26 < f T < 17``), 10 % at ``f T = 3.2`` for order 8 and 5 % at
``f T = 6.3`` for order 16 (below 1 % for ``f T < 4.9``). Variances are
integrals over a spectrum and do much better: for a random walk of
intensity ``q`` every order gives the exact ``q T/3``; on lightly damped
pointing-loop spectra with most variance between ``f T = 0.1`` and 100 the
order-2 RPE variance errs by up to 8 %, order 8 by up to 0.7 % and order 16
by about 0.1 % (measured with :func:`variance_spectrum` and the exact filter;
the error is not monotone in the order where variance sits at large ``f T``,
on the exact filter's ripple). The trailing window is the worst placement
for a random walk: averaged over the position of ``t`` in the window the
variance is ``q T/6`` (centred: ``q T/12``).

Spectra (:func:`variance_spectrum`): the output variance density per Hz on a
dense grid, from which the dominant band is read; with the exact window
filter its integral is the exact-window RPE variance, which measures the Pade
error of a given case.

Monte Carlo (:func:`monte_carlo_rpe`): exact discretisation of the
continuous white noise (Van Loan), several seeded records started with the
stable part in its stationary distribution, and the RPE formed with the exact
sliding window (the window integral is carried as a state), not the filter.

Units: time s, frequency Hz, outputs in the model's units (rad for angles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.integrate
import scipy.linalg

from arcsec.design.loops import PointingLoop, _wiring  # _wiring: the loop equations' matrices
from arcsec.design.origin_split import split_origin

STATIONARY = "stationary"
RANDOM_WALK = "random walk"
UNBOUNDED = "faster than a random walk"
#: Relative size below which a free-block Markov parameter counts as structurally zero.
STRUCTURAL_ZERO = 1e-7


# --- noise inputs of a pointing loop ---------------------------------------------------------

@dataclass(frozen=True, eq=False)
class LoopNoiseInputs:
    """Closed-loop state matrix and where white noise enters it.

    States are ordered as in :func:`design.loops.closed_loop_matrices` (plant then
    controller). Columns of the noise matrices follow the loop channels.

    Attributes
    ----------
    A : numpy.ndarray
        Closed-loop state matrix (n, n), 1/s.
    rate_noise : numpy.ndarray
        (n, m): input matrix of a rate (rad/s) added at each channel's gyro input.
    torque_noise : numpy.ndarray
        (n, m): input matrix of a torque (N*m) added at each channel's actuator output
        (the plant torque input).
    C : numpy.ndarray
        (p, n): the plant outputs named ``output_names``.
    output_names : tuple of str
        Names of the rows of ``C``.
    """

    A: np.ndarray
    rate_noise: np.ndarray
    torque_noise: np.ndarray
    C: np.ndarray
    output_names: tuple[str, ...]

    def outputs(self, names) -> np.ndarray:
        """Rows of ``C`` for the named plant outputs.

        Parameters
        ----------
        names : sequence of str
            Output names, each one of ``output_names``.

        Returns
        -------
        numpy.ndarray
            (len(names), n) output matrix, output units per state unit.
        """
        return self.C[[self.output_names.index(n) for n in names]]


def loop_noise_inputs(plant, loop: PointingLoop) -> LoopNoiseInputs:
    """Noise input matrices of ``loop`` closed around ``plant``.

    With ``u = -chain(y + n) + d`` the closed loop is
    ``xp' = ... - Bu Dk n + Bu d``, ``xk' = ... + Bk n`` (``Bu`` the plant's
    actuator columns, ``(Ak, Bk, Ck, Dk)`` the channel chains).

    Parameters
    ----------
    plant : control.StateSpace
        Named open-loop plant.
    loop : PointingLoop
        The channels closed around it.

    Returns
    -------
    LoopNoiseInputs
        Closed-loop ``A``, rate- and torque-noise input matrices and the plant outputs.
    """
    w = _wiring(plant, loop)
    nk = w.Ak.shape[0]
    Bu = w.Bp[:, w.iu]
    return LoopNoiseInputs(
        A=w.A(), rate_noise=np.vstack([-Bu @ w.Dk, w.Bk]),
        torque_noise=np.vstack([Bu, np.zeros((nk, Bu.shape[1]))]),
        C=np.hstack([w.Cp, np.zeros((w.Cp.shape[0], nk))]),
        output_names=tuple(plant.output_labels))


def differentiated_input(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple:
    """``(A, B, C A)``: the response ``y`` to ``n`` when ``x' = A x + B dn/dt``, ``y = C x``.

    With ``xi' = A xi + B n`` the state is ``x = xi' = A xi + B n``, so
    ``y = C A xi + C B n``; the direct term must vanish (``C B = 0``), else a
    white ``n`` gives infinite output variance.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s.
    B : numpy.ndarray
        Matrix through which ``dn/dt`` enters.
    C : numpy.ndarray
        Output matrix.

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C A)``: the model driven by ``n`` itself.

    Raises
    ------
    ValueError
        If ``C B != 0``.
    """
    feedthrough = C @ B
    if np.any(np.abs(feedthrough) > STRUCTURAL_ZERO * np.linalg.norm(C) * np.linalg.norm(B)):
        raise ValueError("C B != 0: a differentiated white noise reaches the output directly "
                         "(infinite variance)")
    return A, B, C @ A


# --- free (origin) modes ---------------------------------------------------------------------

# --- covariance ------------------------------------------------------------------------------

@dataclass(frozen=True)
class OutputCovariance:
    """Output covariance of a system driven by unit white noise.

    Attributes
    ----------
    stationary : numpy.ndarray
        (p, p) steady-state covariance of the stable modes' part of the output,
        output^2; the whole output covariance when ``growth`` is :data:`STATIONARY`.
    diffusion : numpy.ndarray
        (p, p) covariance growth rate, output^2/s, when ``growth`` is
        :data:`RANDOM_WALK` (the free modes are excited and observed); NaN for
        :data:`UNBOUNDED`.
    growth : str
        :data:`STATIONARY`, :data:`RANDOM_WALK` or :data:`UNBOUNDED` (no finite steady state).
    """

    stationary: np.ndarray
    diffusion: np.ndarray
    growth: str

    @property
    def finite(self) -> bool:
        """True when the output has a finite steady-state covariance."""
        return self.growth == STATIONARY


def _free_growth(F: np.ndarray, Bf: np.ndarray, Cf: np.ndarray,
                 scale: float) -> tuple[str, np.ndarray]:
    """Growth class and random-walk diffusion from the Markov parameters ``Cf F^k Bf``.

    ``Cf F^k Bf`` counts as zero below :data:`STRUCTURAL_ZERO` ``* scale * max(|F|, 1)^k``,
    ``scale`` = ``|C T| |T^-1 B|`` of the whole split system.
    """
    p, nf = Cf.shape[0], F.shape[0]
    zero = np.zeros((p, p))
    if nf == 0:
        return STATIONARY, zero
    rho = max(np.linalg.norm(F), 1.0)
    markov, FkB = [], Bf
    for k in range(nf):
        markov.append(np.linalg.norm(Cf @ FkB) > STRUCTURAL_ZERO * scale * rho**k)
        FkB = F @ FkB
    if not any(markov):
        return STATIONARY, zero
    if not any(markov[1:]):
        M0 = Cf @ Bf
        return RANDOM_WALK, M0 @ M0.T
    return UNBOUNDED, np.full((p, p), np.nan)


def output_covariance(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> OutputCovariance:
    """Steady-state covariance of ``y = C x``, ``x' = A x + B w`` (unit white ``w``).

    Modes at the origin are split off (:func:`split_origin`); the rest must be
    stable. Solves ``R X + X R' + B_r B_r' = 0``.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    B : numpy.ndarray
        Input matrix for unit-intensity white noise (n x m).
    C : numpy.ndarray
        Output matrix (p x n), output units per state unit.

    Returns
    -------
    OutputCovariance
        Stationary covariance (output^2), its growth class and diffusion rate.

    Raises
    ------
    ValueError
        If a mode off the origin is unstable.
    """
    s = split_origin(A)
    Bw, Cw = s.Tinv @ B, C @ s.T
    if s.R.size and np.max(np.linalg.eigvals(s.R).real) >= 0:
        raise ValueError("the system has unstable modes off the origin; no steady state")
    Br, Cr = Bw[s.nf:], Cw[:, s.nf:]
    X = scipy.linalg.solve_continuous_lyapunov(s.R, -Br @ Br.T)
    stat = Cr @ X @ Cr.T
    growth, diffusion = _free_growth(s.F, Bw[:s.nf], Cw[:, :s.nf],
                                     np.linalg.norm(Cw) * np.linalg.norm(Bw))
    return OutputCovariance(stationary=0.5 * (stat + stat.T), diffusion=diffusion, growth=growth)


@dataclass(frozen=True, eq=False)
class NoiseDiscretisation:
    """Exact sampled white-noise response over a step ``h``.

    ``x[k+1] = phi x[k] + v[k]`` with ``v[k]`` zero-mean Gaussian, independent
    between steps.

    Attributes
    ----------
    h : float
        Step, s.
    phi : numpy.ndarray
        ``exp(A h)`` (n, n).
    q : numpy.ndarray
        Covariance of ``v``, ``int_0^h exp(A s) B B' exp(A' s) ds`` (n, n), state units^2.
    """

    h: float
    phi: np.ndarray
    q: np.ndarray


def discretise_noise(A: np.ndarray, B: np.ndarray, h: float) -> NoiseDiscretisation:
    """Van Loan: ``expm(h [[-A, B B'], [0, A']])`` gives ``phi`` and ``q`` for step ``h``.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    B : numpy.ndarray
        Input matrix of unit-intensity white noise (n x m).
    h : float
        Step, s.

    Returns
    -------
    NoiseDiscretisation
        ``phi`` and the noise covariance ``q`` over one step.
    """
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, B @ B.T, A.T
    E = scipy.linalg.expm(M * h)
    phi = E[n:, n:].T
    q = phi @ E[:n, n:]
    return NoiseDiscretisation(h=float(h), phi=phi, q=0.5 * (q + q.T))


def covariance_after(A: np.ndarray, B: np.ndarray, C: np.ndarray, t_s: float) -> np.ndarray:
    """Exact output covariance at time ``t_s`` from ``x(0) = 0`` under unit white noise.

    Van Loan over a short step ``h = t_s / 2^k`` (``||A|| h <= 1/2``), then ``k``
    doublings ``Q(2h) = phi(h) Q(h) phi(h)' + Q(h)``, ``phi(2h) = phi(h)^2``.
    Valid with modes at the origin (the APE of a random walk grows with ``t_s``).

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    B : numpy.ndarray
        Input matrix for unit-intensity white noise (n x m).
    C : numpy.ndarray
        Output matrix (p x n), output units per state unit.
    t_s : float
        Time since the start, s (> 0).

    Returns
    -------
    numpy.ndarray
        (p, p) covariance, output^2.

    Raises
    ------
    ValueError
        If ``t_s`` is not positive.
    """
    if not t_s > 0:
        raise ValueError(f"t_s must be > 0, got {t_s}")
    k = max(0, int(np.ceil(np.log2(2 * max(np.linalg.norm(A, 1), 1e-12) * t_s))))
    d = discretise_noise(A, B, t_s / 2**k)
    phi, q = d.phi, d.q
    for _ in range(k):
        q = phi @ q @ phi.T + q
        phi = phi @ phi
    out = C @ q @ C.T
    return 0.5 * (out + out.T)


# --- RPE metric filter -----------------------------------------------------------------------

def _pade_window_mean(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Ascending coefficients ``(num, den)`` in ``x = sT`` of the Pade window mean.

    ``exp(-x) ~ Q(-x)/Q(x)`` ([n/n] Pade, ``Q(x) = sum_k c_k x^k``,
    ``c_k = (2n-k)! n! / ((2n)! k! (n-k)!)``) turns the window mean
    ``(1 - exp(-x))/x`` into ``N(x)/Q(x)`` with ``N(x) = (Q(x) - Q(-x))/x =
    2 sum_{k odd} c_k x^(k-1)``; ``den`` is ``Q`` made monic.
    """
    if not (isinstance(order, int | np.integer) and 1 <= order <= 16):
        raise ValueError(f"Pade order must be an integer in 1..16, got {order}")
    n = int(order)
    c = np.array([math.factorial(2 * n - k) * math.factorial(n)
                  / (math.factorial(2 * n) * math.factorial(k) * math.factorial(n - k))
                  for k in range(n + 1)])
    num = np.zeros(n)
    num[0::2] = 2 * c[1::2]
    return num / c[n], c / c[n]


def rpe_filter(window_s: float, order: int = 2) -> tuple:
    """``(A, B, C, D)`` of the Pade RPE filter ``1 - N(sT)/Q(sT)`` of ``order``.

    Order 2 is the handbook's ``((sT)^2 + 6sT)/((sT)^2 + 6sT + 12)``. Companion
    form in the scaled variable ``x = sT`` (``A = A_x/T``, ``B = B_x/T``).

    Parameters
    ----------
    window_s : float
        RPE window T, s (> 0).
    order : int, optional
        Pade order (number of filter states).

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C, D)`` of the filter, A in 1/s, unit high-frequency gain.

    Raises
    ------
    ValueError
        If ``window_s`` is not positive.
    """
    if not window_s > 0:
        raise ValueError(f"window_s must be > 0, got {window_s}")
    num, den = _pade_window_mean(order)
    n = num.size
    Ax = np.zeros((n, n))
    Ax[:-1, 1:] = np.eye(n - 1)
    Ax[-1] = -den[:n]
    Bx = np.zeros((n, 1))
    Bx[-1, 0] = 1.0
    return Ax / window_s, Bx / window_s, -num[None, :], np.ones((1, 1))


def rpe_filter_response(window_s: float, freq_hz, order: int | None = None) -> np.ndarray:
    """Frequency response of the trailing-window RPE filter.

    Parameters
    ----------
    window_s : float
        RPE window T, s.
    freq_hz : float or array_like
        Frequencies, Hz.
    order : int, optional
        None: the exact ``1 - (1 - exp(-sT))/(sT)`` (0 at f = 0); else the Pade form of
        :func:`rpe_filter` of that order.

    Returns
    -------
    numpy.ndarray
        Complex response (dimensionless).
    """
    x = 2j * np.pi * np.asarray(freq_hz, dtype=float) * window_s
    if order is not None:
        num, den = _pade_window_mean(order)
        return 1 - np.polyval(num[::-1], x) / np.polyval(den[::-1], x)
    small = np.abs(x) < 1e-4
    safe = np.where(small, 1.0, x)
    mean = np.where(small, 1 - x / 2 + x * x / 6, -np.expm1(-safe) / safe)
    return 1 - mean


def with_rpe_filter(A: np.ndarray, B: np.ndarray, C: np.ndarray, window_s: float,
                    order: int = 2) -> tuple:
    """``(A, B, C)`` with each output through the Pade RPE filter (``order`` states per output).

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    B : numpy.ndarray
        Input matrix for unit-intensity white noise (n x m).
    C : numpy.ndarray
        Output matrix (p x n), output units per state unit.
    window_s : float
        RPE window, s.
    order : int, optional
        Pade order.

    Returns
    -------
    tuple of numpy.ndarray
        Augmented ``(A, B, C)`` whose outputs are the filtered outputs (output units).
    """
    Af, Bf, Cf, Df = rpe_filter(window_s, order)
    p, n = C.shape
    I = np.eye(p)
    Aa = np.block([[A, np.zeros((n, order * p))], [np.kron(I, Bf) @ C, np.kron(I, Af)]])
    Ba = np.vstack([B, np.zeros((order * p, B.shape[1]))])
    Ca = np.hstack([Df[0, 0] * C, np.kron(I, Cf)])
    return Aa, Ba, Ca


def rpe_covariance(A: np.ndarray, B: np.ndarray, C: np.ndarray, window_s: float,
                   order: int = 2) -> OutputCovariance:
    """Steady-state covariance of the trailing-window RPE of ``y = C x`` (Pade filter).

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    B : numpy.ndarray
        Input matrix for unit-intensity white noise (n x m).
    C : numpy.ndarray
        Output matrix (p x n), output units per state unit.
    window_s : float
        RPE window, s.
    order : int, optional
        Pade order.

    Returns
    -------
    OutputCovariance
        Stationary covariance (output^2), its growth class and diffusion rate.
    """
    return output_covariance(*with_rpe_filter(A, B, C, window_s, order))


# --- spectra ---------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class VarianceSpectrum:
    """Variance density of a summed output, per Hz over ``f > 0`` (both signs folded in).

    Attributes
    ----------
    freq_hz : numpy.ndarray
        Frequencies (N,), Hz.
    density : numpy.ndarray
        Variance density (N,), output^2/Hz.
    window_s : float or None
        RPE window applied, s (None: raw output).
    """

    freq_hz: np.ndarray
    density: np.ndarray
    window_s: float | None

    def _cumulative(self) -> np.ndarray:
        return scipy.integrate.cumulative_simpson(self.density, x=self.freq_hz, initial=0.0)

    @property
    def variance(self) -> float:
        """Integral of the density by Simpson's rule on the grid, output^2."""
        return float(self._cumulative()[-1])

    def band(self, fraction: float = 0.8) -> tuple[float, float]:
        """Band holding the central ``fraction`` of the variance (equal tails).

        Parameters
        ----------
        fraction : float, optional
            Fraction of the variance inside the band (0..1).

        Returns
        -------
        tuple of float
            ``(low, high)``, Hz.
        """
        cum = np.maximum.accumulate(self._cumulative())
        tail = 0.5 * (1 - fraction) * cum[-1]
        return (float(np.interp(tail, cum, self.freq_hz)),
                float(np.interp(cum[-1] - tail, cum, self.freq_hz)))

    @property
    def peak_hz(self) -> float:
        """Frequency (Hz) of the largest variance per logarithmic frequency, ``f S(f)``."""
        return float(self.freq_hz[np.argmax(self.freq_hz * self.density)])


def frequency_grid(A: np.ndarray, lo_hz: float = 1e-6, hi_hz: float = 1e3,
                   per_decade: int = 400) -> np.ndarray:
    """Log grid refined around every lightly damped eigenvalue of ``A``.

    Each resonance ``|Im lam|/2 pi`` gets 141 extra points spaced as ``sinh`` of a
    uniform grid: a tenth of a half-power width apart at the peak, out to 550
    widths either side.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s.
    lo_hz, hi_hz : float, optional
        Ends of the logarithmic grid, Hz.
    per_decade : int, optional
        Logarithmic points per decade.

    Returns
    -------
    numpy.ndarray
        Sorted unique frequencies, Hz.
    """
    decades = np.log10(hi_hz / lo_hz)
    grid = [np.geomspace(lo_hz, hi_hz, int(per_decade * decades) + 1)]
    lam = np.linalg.eigvals(A)
    offsets = np.sinh(np.linspace(-7.0, 7.0, 141))
    for mu in lam[lam.imag > 0]:
        f, width = mu.imag / (2 * np.pi), max(-mu.real, 1e-12) / (2 * np.pi)
        pts = f + width * offsets
        grid.append(pts[(pts > lo_hz) & (pts < hi_hz)])
    return np.unique(np.concatenate(grid))


def variance_spectrum(A: np.ndarray, B: np.ndarray, C: np.ndarray, freq_hz,
                      window_s: float | None = None, order: int | None = None
                      ) -> VarianceSpectrum:
    """Variance density of ``sum_k y_k`` powers, ``2 sum_kj |F(jw) H_kj(jw)|^2`` per Hz.

    ``H = C (jw - A)^-1 B`` (unit white inputs). The response is evaluated in the
    split coordinates of :func:`split_origin`: a small solve for the origin block
    and a modal sum for the rest.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    B : numpy.ndarray
        Input matrix for unit-intensity white noise (n x m).
    C : numpy.ndarray
        Output matrix (p x n), output units per state unit.
    freq_hz : array_like
        Frequencies, Hz (> 0).
    window_s : float, optional
        With a window (s), each output goes through the trailing-window RPE filter ``F``.
    order : int, optional
        None: the exact filter; else the Pade form of that order.

    Returns
    -------
    VarianceSpectrum
        Density in output^2/Hz.
    """
    f = np.asarray(freq_hz, dtype=float)
    jw = 2j * np.pi * f
    s = split_origin(A)
    Bw, Cw = s.Tinv @ B, C @ s.T
    nf = s.nf
    lam, V = np.linalg.eig(s.R)
    left = Cw[:, nf:] @ V                                     # (p, r)
    right = np.linalg.solve(V, Bw[nf:])                       # (r, m)
    H = (left[None, :, :] / (jw[:, None, None] - lam[None, None, :])) @ right
    if nf:
        resolvent = jw[:, None, None] * np.eye(nf) - s.F
        H += Cw[:, :nf] @ np.linalg.solve(resolvent, Bw[None, :nf])
    if window_s is not None:
        H *= rpe_filter_response(window_s, f, order)[:, None, None]
    return VarianceSpectrum(freq_hz=f, density=2 * np.sum(np.abs(H) ** 2, axis=(1, 2)),
                            window_s=window_s)


# --- budget ----------------------------------------------------------------------------------

def allowable_level(sigma_per_unit: float, requirement: float, k_sigma: float = 3.0,
                    deterministic: float = 0.0, other_variance: float = 0.0) -> float:
    """Largest noise level ``a`` with ``deterministic + k sqrt(a^2 s1^2 + other) <= requirement``.

    Closed form. The error is linear in the level, its variance in the PSD.

    Parameters
    ----------
    sigma_per_unit : float
        ``s1``, the 1-sigma error at unit level (error units per level unit).
    requirement : float
        Allowed error, error units (e.g. rad).
    k_sigma : float, optional
        Multiple of sigma that must fit (dimensionless).
    deterministic : float, optional
        Deterministic error added linearly, error units.
    other_variance : float, optional
        Variance of independent random contributions, error units^2.

    Returns
    -------
    float
        The level, in the noise source's units; NaN when the other terms alone
        exceed the requirement, inf when the source has no effect.
    """
    room = ((requirement - deterministic) / k_sigma) ** 2 - other_variance
    if requirement - deterministic < 0 or room < 0:
        return float("nan")
    if sigma_per_unit == 0:
        return float("inf")
    return float(np.sqrt(room) / sigma_per_unit)


# --- Monte Carlo -----------------------------------------------------------------------------

@dataclass(frozen=True)
class MonteCarloRPE:
    """Monte Carlo RPE variance per output with its standard error.

    Each of ``records`` independent records gives one time-average of ``rpe^2``
    over its samples after the first window.

    Attributes
    ----------
    variance : tuple of float
        Mean over the records, per output, output^2.
    standard_error : tuple of float
        Standard deviation of the record means over ``sqrt(records)``, output^2.
    window_s : float
        RPE window, s.
    records : int
        Number of records.
    record_s : float
        Record length, s.
    dt_s : float
        Step, s.
    seed : int
        Seed of ``numpy.random.default_rng``.
    """

    variance: tuple[float, ...]
    standard_error: tuple[float, ...]
    window_s: float
    records: int
    record_s: float
    dt_s: float
    seed: int


def _psd_sqrt(q: np.ndarray) -> np.ndarray:
    """The symmetric square root of a positive semidefinite ``q`` (unique, so it does not
    depend on how an eigensolver picks vectors inside a cluster of eigenvalues)."""
    vals, vecs = np.linalg.eigh(0.5 * (q + q.T))
    return (vecs * np.sqrt(np.clip(vals, 0.0, None))) @ vecs.T


def monte_carlo_rpe(A: np.ndarray, B: np.ndarray, C: np.ndarray, window_s: float, dt_s: float,
                    record_s: float, records: int, seed: int) -> MonteCarloRPE:
    """RPE variance of ``y = C x`` from seeded simulations with exact white-noise sampling.

    The state is augmented with ``z = int y dt``, so the window mean
    ``(z(t) - z(t - T))/T`` is exact; the augmented model is discretised exactly
    (:func:`discretise_noise`). Each record starts with the stable modes drawn from
    their stationary distribution and the free modes and ``z`` at zero, which makes
    the RPE stationary from the first full window (it sees only the stable part and
    the noise increments). The records run side by side.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    B : numpy.ndarray
        Input matrix for unit-intensity white noise (n x m).
    C : numpy.ndarray
        Output matrix (p x n), output units per state unit.
    window_s : float
        RPE window T, s; a whole number of steps, shorter than ``record_s``.
    dt_s : float
        Step, s.
    record_s : float
        Length of each record, s.
    records : int
        Number of independent records.
    seed : int
        Seed of ``numpy.random.default_rng``, which draws all noise.

    Returns
    -------
    MonteCarloRPE
        Variance per output (output^2) and its standard error.

    Raises
    ------
    ValueError
        If ``window_s`` is not a whole number of steps shorter than ``record_s``.
    """
    w = int(round(window_s / dt_s))
    steps = int(round(record_s / dt_s))
    if w < 1 or abs(w * dt_s - window_s) > 1e-9 * window_s or steps <= w:
        raise ValueError("window_s must be a whole number of steps dt_s, shorter than record_s")
    n, p = A.shape[0], C.shape[0]
    Az = np.block([[A, np.zeros((n, p))], [C, np.zeros((p, p))]])
    Bz = np.vstack([B, np.zeros((p, B.shape[1]))])
    d = discretise_noise(Az, Bz, dt_s)
    L = _psd_sqrt(d.q)
    rng = np.random.default_rng(seed)

    s = split_origin(A)
    Br = (s.Tinv @ B)[s.nf:]
    Xr = scipy.linalg.solve_continuous_lyapunov(s.R, -Br @ Br.T)
    x = np.zeros((n + p, records))
    x[:n] = s.T[:, s.nf:] @ (_psd_sqrt(0.5 * (Xr + Xr.T)) @ rng.standard_normal(
        (Xr.shape[0], records)))

    y = np.empty((steps + 1, p, records))
    z = np.empty((steps + 1, p, records))
    y[0], z[0] = C @ x[:n], x[n:]
    chunk = 2048
    for start in range(0, steps, chunk):
        k = min(chunk, steps - start)
        kicks = (L @ rng.standard_normal((n + p, k * records))).reshape(n + p, k, records)
        for j in range(k):
            x = d.phi @ x + kicks[:, j]
            y[start + j + 1], z[start + j + 1] = C @ x[:n], x[n:]
    rpe = y[w:] - (z[w:] - z[:-w]) / window_s
    per_record = np.mean(rpe**2, axis=0)                    # (p, records)
    return MonteCarloRPE(variance=tuple(float(v) for v in per_record.mean(axis=1)),
                         standard_error=tuple(float(v) for v in
                                              per_record.std(axis=1, ddof=1) / np.sqrt(records)),
                         window_s=w * dt_s, records=records, record_s=steps * dt_s, dt_s=dt_s,
                         seed=seed)
