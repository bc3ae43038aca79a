"""Actuator fault estimation (10), (11).

``f_a,1 = M1 x1' - C1 x2 x3 - u1`` (10) and ``f_a,2 = M2 x2' - C2 x1 x3 - u2`` (11)
(the paper's ``0.5 x1' + 0.15 x2 x3 - u1`` and ``0.4 x2' - 0.05 x1 x3 - u2``).

A :class:`FaultEstimator` is one discrete form: the FIR weights it applies to
the three terms (the measured state whose derivative is needed, the product of
two measured states, the applied input). The closed loop and
:func:`estimate_faults` run any of them. The forms, selected by
``Scenario.estimator`` (:data:`ESTIMATORS`):

``"kernel"`` (default)
    One kernel for every term. The derivative term is filtered by eq. (1),
    whose kernel is the derivative of ``g(s) = 6 s (T - s) / T^3``; the other
    terms (state products, applied input) are filtered by ``g`` itself. Since
    ``integral g x' = integral g' x`` (``g`` vanishes at both ends), this is
    ``integral g(s) f_a(t - s) ds``: exact for a fault constant over the
    window, settled one window after a step, and the current input has
    weight ``g(0) = 0``, so there is no algebraic loop through ``u``.
``"literal"``
    (10), (11) as written, with eq. (1)'s delayed derivative and the input
    applied during the last sample. ``u_k - u_{k-1}`` then acts as an
    integrator of gain 1 per sample on a delayed estimate: the inputs chatter
    between the saturation limits (kept to show why).
``"jacobi1"``
    The Jacobi differentiator with truncation order N = 1 (less delay, more
    noise than eq. (1)) for the derivatives, and the other terms through its
    discrete dual kernels (:func:`dual_kernels`), so the estimate is again a
    weighted mean of the fault over the window.
``"savgol"``
    The Savitzky-Golay first derivative of the same window (``T_win / Ts + 1``
    samples), as :func:`scipy.signal.savgol_coeffs` defines it: the slope of the
    unweighted least-squares parabola (``SAVGOL_ORDER = 2``) read at the newest
    sample (``pos = window - 1``), so it is causal *and* without delay on
    quadratics; the other terms through its dual kernels. (Read at the centre
    instead, with its half-window delay, a parabola's slope is the unweighted
    least-squares line's: eq. (1) but for the trapezoid's half end weights,
    noise gain 3.413 against 3.438 -- the kernel form again.)
``"ekf"``
    An extended Kalman filter on the state augmented with the faults
    (:mod:`ftc_core.ekf`), not a FIR form: :func:`fault_estimator` returns its
    :class:`~ftc_core.ekf.KalmanFaultEstimator`.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

from .arguments import require
from .derivative import causal_fir, derivative_weights, finite_real, window_samples
from .ekf import KalmanFaultEstimator, kalman_estimator
from .model import C1, C2, M1, M2, PAPER_BODY, RigidBody
from .recursive import LinearEstimator, kind_of, recursive_record

SAVGOL_ORDER = 2
"""Polynomial order of the ``"savgol"`` differentiator (2: the lowest whose slope at the newest
sample differs from the slope at the centre)."""
MAX_SAMPLE = 1e150
"""Largest magnitude of a measurement or input :func:`estimate_faults` takes: the products ``x2 x3``,
``x1 x3`` of (10), (11) stay finite (float64 overflows at 1.8e308), and so do the filtered sums."""


@njit(cache=True, error_model="numpy")
def eq10(mc, dx1: float, x2x3: float, u1: float) -> float:
    """(10): ``f_a,1 = M1 x1' - C1 x2 x3 - u1``."""
    return mc[M1] * dx1 - mc[C1] * x2x3 - u1


@njit(cache=True, error_model="numpy")
def eq11(mc, dx2: float, x1x3: float, u2: float) -> float:
    """(11): ``f_a,2 = M2 x2' - C2 x1 x3 - u2``."""
    return mc[M2] * dx2 - mc[C2] * x1x3 - u2


def state_kernel_weights(T_win: float, Ts: float) -> np.ndarray:
    """Trapezoidal weights of ``g(s) = 6 s (T - s) / T^3`` on ``y[k - j]``, ``j = 0..L``; sum 1."""
    L = window_samples(T_win, Ts)
    j = np.arange(L + 1, dtype=float)
    g = j * (L - j)
    return g / g.sum()


def input_kernel_weights(T_win: float, Ts: float) -> np.ndarray:
    """Exact weights of ``g`` on the zero-order-hold input ``u[k - 1 - j]``, ``j = 0..L-1``.

    ``G_j = integral_{j Ts}^{(j+1) Ts} g(s) ds = 6 / L^3 (L j + L/2 - j^2 - j - 1/3)``, sum 1.
    The input of the current sample has weight 0.
    """
    L = window_samples(T_win, Ts)
    j = np.arange(L, dtype=float)
    return 6.0 / L**3 * (L * j + L / 2 - j**2 - j - 1.0 / 3.0)


def dual_kernels(w: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """State and input weights that pair with the derivative FIR ``w`` (summation by parts).

    With ``c_j = sum_{i <= j} w_i`` (``c_L = 0``: ``w`` annihilates constants),
    ``sum_j w_j x[k-j] = sum_{j<L} c_j (x[k-j] - x[k-j-1])``, and the increment over a
    sample is the integral of ``x'`` over it. So the input held over sample ``j``,
    ``u[k-1-j]``, gets the weight ``G_j = Ts c_j`` exactly, and a term sampled at the
    sample times, the trapezoid ``g_j = (G_{j-1} + G_j) / 2``. Both sum to 1 when ``w``
    differentiates a line exactly. Returns ``(g, G)``.
    """
    G = Ts * np.cumsum(w)[:-1]
    g = 0.5 * (np.concatenate([[0.0], G]) + np.concatenate([G, [0.0]]))
    return g, G


@dataclass(frozen=True, eq=False)
class FaultEstimator:
    """A discrete form of (10), (11): one causal FIR filter per term.

    Attributes
    ----------
    name : str
        Key in :data:`ESTIMATORS`.
    derivative : (L + 1,) array
        Weights on ``y[k - j]`` estimating the derivatives ``x1', x2'`` in (10), (11)
        and ``F1', F2'`` in (15).
    state : array
        Weights on the products ``y2 y3``, ``y1 y3`` at ``k - j``.
    input : array
        Weights on the applied input ``u[k - 1 - j]`` (the current input has none).
    """

    name: str
    derivative: np.ndarray
    state: np.ndarray
    input: np.ndarray

    @property
    def noise_gain(self) -> float:
        """``||w||`` of the derivative weights: white noise of std ``sigma`` gives
        derivative estimates of std ``sigma * noise_gain``."""
        return float(np.sqrt(np.sum(self.derivative ** 2)))


def _kernel(T_win: float, Ts: float) -> tuple:
    return derivative_weights(T_win, Ts), state_kernel_weights(T_win, Ts), input_kernel_weights(T_win, Ts)


def _literal(T_win: float, Ts: float) -> tuple:
    return derivative_weights(T_win, Ts), np.ones(1), np.ones(1)


def _jacobi1(T_win: float, Ts: float) -> tuple:
    w = derivative_weights(T_win, Ts, N=1)
    return (w, *dual_kernels(w, Ts))


def savgol_weights(T_win: float, Ts: float) -> np.ndarray:
    """Savitzky-Golay first-derivative weights on ``y[k - j]``, ``j = 0..L``, read at the newest sample.

    ``scipy.signal.savgol_coeffs(L + 1, SAVGOL_ORDER, deriv=1, delta=Ts, pos=L, use="dot")``
    (which multiply the window oldest first), reversed.
    """
    L = window_samples(T_win, Ts)
    from scipy.signal import savgol_coeffs     # here: scipy.signal is half of ``import ftc_core``'s time

    return savgol_coeffs(L + 1, SAVGOL_ORDER, deriv=1, delta=Ts, pos=L, use="dot")[::-1]


def _savgol(T_win: float, Ts: float) -> tuple:
    w = savgol_weights(T_win, Ts)
    return (w, *dual_kernels(w, Ts))


Estimator = FaultEstimator | KalmanFaultEstimator | LinearEstimator
"""What the closed loop runs: a FIR form, or a recursive estimator (:mod:`ftc_core.recursive`)."""


@dataclass(frozen=True, eq=False)
class EstimatorForm:
    """A fault estimator by name, built for a window and a sampling period: ``form(T_win, Ts)``.

    Passed to :func:`ftc_core.simulate` and :func:`ftc_core.classify` as ``estimator=`` (or by its
    name in :data:`ESTIMATORS`, the values of ``Scenario.estimator``), the way a
    :class:`~ftc_core.reference.ReferenceFamily` is passed as ``family=``.

    Attributes
    ----------
    name : str
        Key in :data:`ESTIMATORS`; what a run's ``scenario.estimator`` records.
    build : callable
        ``build(T_win, Ts)``: the ``(derivative, state, input)`` weights of a discrete form of
        (10), (11), or a recursive estimator (:mod:`ftc_core.recursive`) itself.
    description : str
    jacobi_N : int or None
        The order ``N`` of the Jacobi differentiator its derivatives come from (eq. (1) is ``N = 0``),
        whose delay and cutoff the page shows (:func:`ftc_core.jacobi_estimator`); ``None`` if they
        come from no such differentiator (Savitzky-Golay, a recursive estimator).
    """

    name: str
    build: Callable[[float, float], "tuple | Estimator"]
    description: str = ""
    jacobi_N: int | None = None

    def __call__(self, T_win: float, Ts: float) -> Estimator:
        """The estimator for ``T_win`` and ``Ts`` (cached): a :class:`FaultEstimator` of the weights
        ``build`` gives, with read-only copies of them, or the recursive estimator it builds."""
        return fault_estimator(self, T_win, Ts)


ESTIMATORS = {form.name: form for form in (
    EstimatorForm("kernel", _kernel, "one kernel for every term: eq. (1) and its integral g", jacobi_N=0),
    EstimatorForm("literal", _literal, "(10), (11) as written: eq. (1) and the last input (chatters)", jacobi_N=0),
    EstimatorForm("jacobi1", _jacobi1, "the Jacobi N = 1 differentiator and its dual kernels: less delay, "
                  "more noise", jacobi_N=1),
    EstimatorForm("savgol", _savgol, "the Savitzky-Golay slope at the newest sample and its dual kernels: "
                  "the shortest delay, most noise"),
    EstimatorForm("ekf", kalman_estimator, "an extended Kalman filter on the state and the faults, as fast as "
                  "'kernel'"))}
"""Fault estimators by name (the values of ``Scenario.estimator``): :class:`EstimatorForm` objects."""


def estimator_of(estimator: EstimatorForm | str) -> EstimatorForm:
    """``estimator`` itself, or the form of that name in :data:`ESTIMATORS`; else an error naming
    ``estimator``. A plain ``(T_win, Ts) -> weights`` registered there is taken as a form of that name."""
    if isinstance(estimator, EstimatorForm):
        return estimator
    if isinstance(estimator, str) and estimator in ESTIMATORS:
        form = ESTIMATORS[estimator]
        return form if isinstance(form, EstimatorForm) else _form(estimator, form)
    raise ValueError(f"estimator must be an EstimatorForm or one of {tuple(ESTIMATORS)}, got {estimator!r:.80}")


@lru_cache(maxsize=16)
def _form(name: str, build: Callable) -> EstimatorForm:
    return EstimatorForm(name, build)


def fault_estimator(name: EstimatorForm | str, T_win: float, Ts: float) -> Estimator:
    """The estimator ``name`` (an :class:`EstimatorForm` or its name in :data:`ESTIMATORS`) for a
    window and sampling period: a :class:`FaultEstimator` for a FIR form, the recursive estimator
    (a :class:`~ftc_core.ekf.KalmanFaultEstimator` for ``"ekf"``) otherwise. ``ValueError`` naming
    ``estimator``, ``T_win`` or ``Ts`` if one is not an estimator or a finite real number."""
    return _built(estimator_of(name), finite_real("T_win", T_win), finite_real("Ts", Ts))


@lru_cache(maxsize=64)
def _built(form: EstimatorForm, T_win: float, Ts: float) -> Estimator:
    built = form.build(T_win, Ts)
    if not isinstance(built, tuple):
        return built
    weights = []
    for w in built:
        w = np.array(w, dtype=float)
        w.setflags(write=False)
        weights.append(w)
    return FaultEstimator(form.name, *weights)


def _numbers(name: str, values) -> np.ndarray:
    """``values`` as a float array; ``ValueError`` naming ``name`` if it does not hold numbers."""
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {type(values).__name__} {values!r:.80}") from None


def estimate_faults(y: np.ndarray, u: np.ndarray, T_win: float, Ts: float,
                    estimator: EstimatorForm | str = "kernel", body: RigidBody = PAPER_BODY) -> np.ndarray:
    """Estimate the faults offline from recorded measurements and applied inputs.

    Parameters
    ----------
    y : (n, 3) array
        Measured states, sampled at ``Ts``.
    u : (n, 2) array
        Applied inputs; ``u[k]`` is held over ``[t_k, t_{k+1})``.
    T_win, Ts : float
        Window and sampling period [s].
    estimator : EstimatorForm or str
        The estimator, or its name in :data:`ESTIMATORS`.
    body : RigidBody
        The plant model whose (10), (11) are used.

    Returns
    -------
    (n, 2) array
        ``f_hat[k]``, computed only from data up to sample ``k`` and the inputs
        applied before it. Before the first sample the record is taken at rest
        (first sample repeated). For a FIR form, identical to what :func:`ftc_core.simulate`
        computes online from sample ``T_win / Ts`` on; inside the first window they differ,
        because the loop starts from a pre-roll window of rest measurements and the rest
        input. The ``"ekf"`` starts at rest at ``y[0]`` and runs the same filter as the loop
        (which starts at the true rest state): the difference decays with the filter.

    Raises
    ------
    ValueError
        Naming the argument: ``y`` or ``u`` not numbers, of another shape (no broadcasting), with
        NaN or infinite entries or beyond :data:`MAX_SAMPLE` in magnitude, ``T_win`` or ``Ts`` not
        finite or too short a window, an unknown ``estimator``, or one whose estimate is not finite
        on this record (a recursive filter that diverges far from its model: the ``"ekf"`` beyond
        states of about 1e3).
    TypeError
        Naming ``body``, if it is not a :class:`~ftc_core.model.RigidBody`.
    """
    est = fault_estimator(estimator, T_win, Ts)
    y, u = _numbers("y", y), _numbers("u", u)
    if y.ndim != 2 or y.shape[1] != 3 or len(y) == 0:
        raise ValueError(f"y must be an (n, 3) array of x1, x2, x3 with n >= 1 samples, got shape {y.shape}")
    if u.ndim != 2 or u.shape[1] != 2:
        raise ValueError(f"u must be an (n, 2) array of u1, u2, got shape {u.shape}")
    if len(u) != len(y):
        raise ValueError(f"y and u must have the same number of samples n, got {len(y)} (y) and {len(u)} (u)")
    for name, a in (("y", y), ("u", u)):
        bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
        if bad.size:
            raise ValueError(f"{name} must be finite, got {a[bad[0]].tolist()} at sample {bad[0]} "
                             f"({bad.size} of {len(a)} samples non-finite)")
        big = np.flatnonzero((np.abs(a) > MAX_SAMPLE).any(axis=1))
        if big.size:                                  # the products x2 x3, x1 x3 of (10), (11) would overflow
            raise ValueError(f"{name} must be within [-{MAX_SAMPLE:g}, {MAX_SAMPLE:g}], got {a[big[0]].tolist()} "
                             f"at sample {big[0]} ({big.size} of {len(a)} samples beyond)")
    require("body", body, RigidBody)
    mc = body.coef
    u_prev = np.concatenate([u[:1], u[:-1]])              # input applied during the last sample
    name = estimator_of(estimator).name
    if not isinstance(est, FaultEstimator):               # recursive; the EKF does not depend on the noise level
        try:
            state = est.loop_state(y[0], 0.0, body)
        except ValueError as exc:                         # numpy's LinAlgError is one: no steady covariance
            raise ValueError(f"estimator {name!r} cannot start at y[0] = {y[0].tolist()}: {exc}") from None
        f_hat = recursive_record(kind_of(est), mc, state, y, u_prev, Ts, window_samples(T_win, Ts) + 1)
    else:
        d = causal_fir(y[:, :2], est.derivative)
        p = causal_fir(np.column_stack([y[:, 1] * y[:, 2], y[:, 0] * y[:, 2]]), est.state)
        v = causal_fir(u_prev, est.input)
        f_hat = np.column_stack([eq10(mc, d[:, 0], p[:, 0], v[:, 0]), eq11(mc, d[:, 1], p[:, 1], v[:, 1])])
    bad = np.flatnonzero(~np.isfinite(f_hat).all(axis=1))
    if bad.size:                                          # a recursive filter can diverge far from its model
        raise ValueError(f"estimator {name!r} diverges on this record: its estimate is not finite from sample "
                         f"{bad[0]} on ({bad.size} of {len(f_hat)} samples; y up to {np.abs(y).max():.3g}, u up to "
                         f"{np.abs(u).max():.3g} in magnitude)")
    return f_hat
