"""Actuator fault estimation (10), (11).

``f_a,1 = 0.5 x1' + 0.15 x2 x3 - u1`` (10) and ``f_a,2 = 0.4 x2' - 0.05 x1 x3 - u2`` (11).

Two discrete forms, selected by ``Scenario.estimator``:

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
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .derivative import causal_fir, derivative_weights, window_samples
from .plant import C1, C2, M1, M2

ESTIMATORS = ("kernel", "literal")


@njit(cache=True, error_model="numpy")
def eq10(dx1: float, x2x3: float, u1: float) -> float:
    """(10): ``f_a,1 = 0.5 x1' + 0.15 x2 x3 - u1``."""
    return M1 * dx1 - C1 * x2x3 - u1


@njit(cache=True, error_model="numpy")
def eq11(dx2: float, x1x3: float, u2: float) -> float:
    """(11): ``f_a,2 = 0.4 x2' - 0.05 x1 x3 - u2``."""
    return M2 * dx2 - C2 * x1x3 - u2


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


def estimate_faults(y: np.ndarray, u: np.ndarray, T_win: float, Ts: float,
                    estimator: str = "kernel") -> np.ndarray:
    """Estimate the faults offline from recorded measurements and applied inputs.

    Parameters
    ----------
    y : (n, 3) array
        Measured states, sampled at ``Ts``.
    u : (n, 2) array
        Applied inputs; ``u[k]`` is held over ``[t_k, t_{k+1})``.
    T_win, Ts : float
        Window and sampling period [s].
    estimator : {"kernel", "literal"}

    Returns
    -------
    (n, 2) array
        ``f_hat[k]``, computed only from data up to sample ``k`` and the inputs
        applied before it. Before the first sample the record is taken at rest
        (first sample repeated). Identical to what :func:`ftc_core.simulate` computes online
        from sample ``T_win / Ts`` on; inside the first window they differ, because the
        loop starts from a pre-roll window of rest measurements and the rest input.

    Raises
    ------
    ValueError
        Naming the argument: ``y`` or ``u`` of another shape (no broadcasting),
        ``T_win`` or ``Ts`` not finite or too short a window, an unknown ``estimator``.
    """
    if estimator not in ESTIMATORS:
        raise ValueError(f"estimator must be one of {ESTIMATORS}, got {estimator!r}")
    y = np.asarray(y, dtype=float)
    u = np.asarray(u, dtype=float)
    if y.ndim != 2 or y.shape[1] != 3 or len(y) == 0:
        raise ValueError(f"y must be an (n, 3) array of x1, x2, x3 with n >= 1 samples, got shape {y.shape}")
    if u.ndim != 2 or u.shape[1] != 2:
        raise ValueError(f"u must be an (n, 2) array of u1, u2, got shape {u.shape}")
    if len(u) != len(y):
        raise ValueError(f"y and u must have the same number of samples n, got {len(y)} (y) and {len(u)} (u)")
    w = derivative_weights(T_win, Ts)
    u_prev = np.concatenate([u[:1], u[:-1]])              # input applied during the last sample
    dx1, dx2 = causal_fir(y[:, 0], w), causal_fir(y[:, 1], w)
    p1, p2 = y[:, 1] * y[:, 2], y[:, 0] * y[:, 2]
    if estimator == "literal":
        return np.column_stack([eq10(dx1, p1, u_prev[:, 0]), eq11(dx2, p2, u_prev[:, 1])])
    g, G = state_kernel_weights(T_win, Ts), input_kernel_weights(T_win, Ts)
    return np.column_stack([eq10(dx1, causal_fir(p1, g), causal_fir(u_prev[:, 0], G)),
                            eq11(dx2, causal_fir(p2, g), causal_fir(u_prev[:, 1], G))])
