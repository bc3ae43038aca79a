"""The rigid body (2) with step actuator faults (6).

States ``x = (x1, x2, x3)`` are angular velocities about the principal axes;
the flat outputs are ``F1 = x1`` and ``F2 = x3``.
"""
from __future__ import annotations

import numpy as np
from numba import njit

# Inertia-like coefficients of (2): M_i * x_i' = ...
M1, M2, M3 = 0.5, 0.4, 0.55
C1, C2, C3 = -0.15, 0.05, 0.1
_IM1, _IM2, _IM3 = 1.0 / M1, 1.0 / M2, 1.0 / M3     # multiply, do not divide, in the hot loop


@njit(cache=True, error_model="numpy")
def step_fault(t: float, amplitude: float, t_fault: float) -> float:
    """Step actuator fault (6): ``f_a,i(t) = F_a,i * sigma(t - T_a,i)``."""
    return amplitude if t >= t_fault else 0.0


@njit(cache=True, error_model="numpy")
def rhs(x1: float, x2: float, x3: float, u1: float, u2: float, f1: float, f2: float) -> tuple:
    """Right-hand side of (2) for inputs ``u`` and additive faults ``f``."""
    return ((C1 * x2 * x3 + u1 + f1) * _IM1,
            (C2 * x1 * x3 + u2 + f2) * _IM2,
            (C3 * x1 * x2) * _IM3)


@njit(cache=True, error_model="numpy")
def rk4_step(x1: float, x2: float, x3: float, t: float, h: float, u1: float, u2: float,
             fa1: float, ta1: float, fa2: float, ta2: float) -> tuple:
    """One classical RK4 step of (2) under zero-order-hold inputs ``u``.

    The step faults (6) are evaluated at each stage time, so a fault that
    starts inside the step is seen by the later stages.
    """
    f1, f2 = step_fault(t, fa1, ta1), step_fault(t, fa2, ta2)
    a1, a2, a3 = rhs(x1, x2, x3, u1, u2, f1, f2)
    f1, f2 = step_fault(t + 0.5 * h, fa1, ta1), step_fault(t + 0.5 * h, fa2, ta2)
    b1, b2, b3 = rhs(x1 + 0.5 * h * a1, x2 + 0.5 * h * a2, x3 + 0.5 * h * a3, u1, u2, f1, f2)
    c1, c2, c3 = rhs(x1 + 0.5 * h * b1, x2 + 0.5 * h * b2, x3 + 0.5 * h * b3, u1, u2, f1, f2)
    f1, f2 = step_fault(t + h, fa1, ta1), step_fault(t + h, fa2, ta2)
    d1, d2, d3 = rhs(x1 + h * c1, x2 + h * c2, x3 + h * c3, u1, u2, f1, f2)
    return (x1 + h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1),
            x2 + h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2),
            x3 + h / 6.0 * (a3 + 2.0 * b3 + 2.0 * c3 + d3))


def multiplicative_as_additive(gain_loss: float, u: np.ndarray) -> np.ndarray:
    """Write a multiplicative actuator fault as the additive fault of (2).

    An actuator that delivers ``(1 - gain_loss) * u`` instead of ``u`` acts as
    ``u + f_a`` with ``f_a = -gain_loss * u`` (paper, Section 4).
    """
    return -gain_loss * np.asarray(u, dtype=float)
