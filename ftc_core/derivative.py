"""Algebraic derivative estimation: eq. (1) and the Jacobi family.

Eq. (1) estimates the first derivative of a noisy signal from one window of
length ``T_win``::

    x'(t) = -6 / T^3 * integral_0^T (2 s - T) y(t - s) ds

It is the minimal member of the Jacobi family of Mboup, Join and Fliess
(2009): on the window, ``y`` is fitted in weighted least squares by a
polynomial of degree ``n + N``, with weight ``tau^(alpha - n) (1 - tau)^(beta - n)``
in the age ``tau = s / T`` (``tau = 0`` is the newest sample), and the fit's
``n``-th derivative is read at the age ``tau_e``. (``alpha, beta`` are the exponents
of the integration-by-parts form ``d^n/dtau^n [tau^alpha (1 - tau)^beta]``;
eq. (1) is ``alpha = beta = 1, N = 0, n = 1``.)

Sampled at ``Ts``, the integral becomes a causal FIR filter,
``y^(n)_k = sum_j w[j] y[k - j]``. The quadrature is the trapezoidal rule,
corrected: the weights are those of the *discrete* weighted least-squares fit
(trapezoid weights times the Jacobi weight), so every polynomial of degree
``<= n + N`` is differentiated exactly on the samples, and, at the default
age ``tau_e`` (a root of the n-th derivative of the next discrete orthogonal
polynomial), degree ``n + N + 1`` too. For eq. (1) this removes the plain
trapezoid's slope error ``2 Ts^2 / T^2`` and gives ``y'(t - T/2)`` exactly on
quadratics.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre as leg


@dataclass(frozen=True)
class DerivativeEstimator:
    """A sampled algebraic derivative estimator (causal FIR filter).

    Attributes
    ----------
    weights : ndarray
        ``w[j]`` multiplies ``y[k - j]``, ``j = 0 .. L`` with ``L = T_win / Ts``.
    T_win, Ts : float
        Window length (rounded to whole samples) and sampling period [s].
    alpha, beta, N, n : float, float, int, int
        Jacobi parameters, truncation order and derivative order.
    delay : float
        The estimate at ``t`` is the derivative at ``t - delay`` [s].
    exactness : int
        Highest polynomial degree whose n-th derivative (at ``t - delay``) is
        reproduced exactly on the samples.
    cutoff : float
        Frequency [Hz] where the gain falls 3 dB below the ideal
        differentiator's ``(2 pi f)^n``.
    noise_gain : float
        ``sqrt(sum w^2)``: white measurement noise of std ``sigma`` gives an
        estimate of std ``sigma * noise_gain``.
    """

    weights: np.ndarray
    T_win: float
    Ts: float
    alpha: float
    beta: float
    N: int
    n: int
    delay: float
    exactness: int
    cutoff: float
    noise_gain: float

    def apply(self, y: np.ndarray) -> np.ndarray:
        """Filter a sampled signal causally (axis 0); see :func:`causal_fir`."""
        return causal_fir(y, self.weights)


def causal_fir(y: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """``out[k] = sum_j weights[j] y[k - j]`` along axis 0, same length as ``y``.

    Samples before the first one are taken equal to it (a signal at rest
    before the record starts).
    """
    y = np.asarray(y, dtype=float)
    pad = len(weights) - 1
    padded = np.concatenate([np.repeat(y[:1], pad, axis=0), y], axis=0)
    if y.ndim == 1:
        return np.convolve(padded, weights, mode="valid")
    return np.stack([np.convolve(padded[:, i], weights, mode="valid") for i in range(y.shape[1])], axis=1)


def window_samples(T_win: float, Ts: float) -> int:
    """Number of sampling intervals ``L`` in a window; requires ``T_win >= 2 Ts``."""
    if not Ts > 0:
        raise ValueError(f"Ts must be > 0, got {Ts}")
    if not T_win >= 2 * Ts * (1 - 1e-9):
        raise ValueError(f"T_win must be >= 2*Ts = {2 * Ts:g} s, got T_win={T_win:g} s")
    return max(2, int(round(T_win / Ts)))


def _trapezoid(L: int) -> np.ndarray:
    c = np.ones(L + 1)
    c[0] = c[-1] = 0.5
    return c


def _fit_matrices(L: int, alpha: float, beta: float, n: int, q: int):
    """Legendre Vandermonde in ``u = 2 tau - 1`` and the discrete LS weights."""
    tau = np.arange(L + 1) / L
    with np.errstate(divide="ignore"):
        omega = _trapezoid(L) * tau ** (alpha - n) * (1 - tau) ** (beta - n)
    V = leg.legvander(2 * tau - 1, q + 1)
    return tau, omega, V


def _eval_age(V: np.ndarray, omega: np.ndarray, n: int, q: int) -> float:
    """Smallest age in [0, 1] where the n-th derivative of the degree q+1
    discrete orthogonal polynomial vanishes (the extra-exactness point)."""
    sw = np.sqrt(omega)
    Vq, v = V[:, : q + 1], V[:, q + 1]
    coef, *_ = np.linalg.lstsq(Vq * sw[:, None], v * sw, rcond=None)
    pi = -np.concatenate([coef, [0.0]])
    pi[q + 1] += 1.0                       # P_{q+1} minus its projection, in Legendre basis
    roots = leg.legroots(leg.legder(pi, n))
    roots = np.real(roots[np.abs(np.imag(roots)) < 1e-9])
    taus = np.sort((roots[(roots >= -1 - 1e-12) & (roots <= 1 + 1e-12)] + 1) / 2)
    return float(taus[0])


@lru_cache(maxsize=64)
def _weights(L: int, Ts: float, alpha: float, beta: float, N: int, n: int, tau: float | None):
    """FIR weights and reading age: the n-th time derivative at age ``tau_e``
    of the discrete weighted least-squares fit of degree ``q = n + N``."""
    q, T = n + N, L * Ts
    _, omega, V = _fit_matrices(L, alpha, beta, n, q)
    tau_e = _eval_age(V, omega, n, q) if tau is None else float(tau)
    sw = np.sqrt(omega)
    pinv = np.linalg.pinv(V[:, : q + 1] * sw[:, None]) * sw[None, :]   # fit coefficients = pinv @ y
    dvec = np.array([leg.legval(2 * tau_e - 1, leg.legder(np.eye(q + 1)[m], n)) for m in range(q + 1)])
    w = (-2.0 / T) ** n * dvec @ pinv           # d/dt = -d/ds = -(2/T) d/du, u = 2 tau - 1, s = tau T
    w.setflags(write=False)
    return w, tau_e


def _cutoff(weights: np.ndarray, Ts: float, n: int) -> float:
    """-3 dB frequency of ``|H(f)| / (2 pi f)^n`` (first crossing, Hz)."""
    j = np.arange(len(weights))
    fny = 0.5 / Ts

    def ratio(f):
        H = np.abs(np.exp(-2j * np.pi * np.outer(np.atleast_1d(f), j) * Ts) @ weights)
        return H / (2 * np.pi * np.atleast_1d(f)) ** n

    grid = np.linspace(fny / 4000, fny, 4000)
    below = np.nonzero(ratio(grid) <= 1 / np.sqrt(2))[0]
    if below.size == 0:
        return fny
    lo, hi = (grid[below[0] - 1] if below[0] > 0 else 0.0), grid[below[0]]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ratio(mid)[0] > 1 / np.sqrt(2) else (lo, mid)
    return float(0.5 * (lo + hi))


def _check(T_win, Ts, alpha, beta, N, n, tau) -> int:
    """Validate estimator parameters; return the window length in samples."""
    if int(n) != n or n < 1:
        raise ValueError(f"n (derivative order) must be an integer >= 1, got {n}")
    if int(N) != N or N < 0:
        raise ValueError(f"N (truncation order) must be an integer >= 0, got {N}")
    if alpha < n or beta < n:
        raise ValueError(f"alpha and beta must be >= n = {n}, got alpha={alpha}, beta={beta}")
    L = window_samples(T_win, Ts)
    q = int(n) + int(N)
    if L < q + 1:
        raise ValueError(f"T_win must span at least {q + 1} samples for a degree-{q} fit, "
                         f"got {L + 1} (T_win={T_win:g}, Ts={Ts:g})")
    if tau is not None and not 0.0 <= tau <= 1.0:
        raise ValueError(f"tau must be in [0, 1], got {tau}")
    return L


def jacobi_estimator(T_win: float, Ts: float, alpha: float = 1.0, beta: float = 1.0,
                     N: int = 0, n: int = 1, tau: float | None = None) -> DerivativeEstimator:
    """Build a Jacobi algebraic derivative estimator (Mboup, Join, Fliess 2009).

    Parameters
    ----------
    T_win : float
        Window length [s], at least ``2 * Ts``; rounded to whole samples.
    Ts : float
        Sampling period [s].
    alpha, beta : float
        Jacobi exponents at the newest (``alpha``) and oldest (``beta``) end of
        the window, each ``>= n``. ``alpha = beta = 1`` with ``N = 0, n = 1`` is eq. (1).
    N : int
        Truncation order ``>= 0``: the fit has degree ``n + N``.
    n : int
        Derivative order ``>= 1``.
    tau : float, optional
        Age (fraction of the window) at which the derivative is read. Default:
        the smallest age with one extra degree of exactness (``1/2`` for eq. (1)).
        ``tau = 0`` gives no delay but one degree less exactness.

    Returns
    -------
    DerivativeEstimator
    """
    L = _check(T_win, Ts, alpha, beta, N, n, tau)
    n, N, q = int(n), int(N), int(n) + int(N)
    T = L * Ts
    w, tau_e = _weights(L, float(Ts), float(alpha), float(beta), N, n, tau)
    w = w.copy()
    exactness = q + 1 if tau is None else q
    return DerivativeEstimator(weights=w, T_win=T, Ts=Ts, alpha=float(alpha), beta=float(beta),
                               N=N, n=n, delay=tau_e * T, exactness=exactness,
                               cutoff=_cutoff(w, Ts, n), noise_gain=float(np.sqrt(np.sum(w**2))))


def derivative_weights(T_win: float, Ts: float, alpha: float = 1.0, beta: float = 1.0,
                       N: int = 0, n: int = 1) -> np.ndarray:
    """FIR weights ``w`` of a sampled algebraic derivative estimator.

    ``y^(n)_k ~ sum_j w[j] * y[k - j]``, ``j = 0 .. T_win/Ts``. The defaults are
    eq. (1): ``y'(t - T_win/2)``, exact on quadratics. See :func:`jacobi_estimator`.
    """
    L = _check(T_win, Ts, alpha, beta, N, n, None)
    return _weights(L, float(Ts), float(alpha), float(beta), int(N), int(n), None)[0].copy()
