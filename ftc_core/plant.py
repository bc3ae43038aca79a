"""The rigid body (2) with step actuator faults (6).

States ``x = (x1, x2, x3)`` are angular velocities about the principal axes;
the flat outputs are ``F1 = x1`` and ``F2 = x3``.
"""
from __future__ import annotations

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
def actuator_fault(t: float, u: float, amplitude: float, t_fault: float, loss: float) -> float:
    """Additive fault on an actuator from ``T_a,i`` on: the step (6) plus a loss of
    effectiveness written as additive (Section 4). An actuator that delivers
    ``(1 - loss) u`` acts as ``u + f`` with ``f = -loss u``."""
    return step_fault(t, amplitude, t_fault) - (loss * u if t >= t_fault else 0.0)


@njit(cache=True, error_model="numpy")
def rhs(x1: float, x2: float, x3: float, u1: float, u2: float, f1: float, f2: float) -> tuple:
    """Right-hand side of (2) for inputs ``u`` and additive faults ``f``."""
    return ((C1 * x2 * x3 + u1 + f1) * _IM1,
            (C2 * x1 * x3 + u2 + f2) * _IM2,
            (C3 * x1 * x2) * _IM3)


@njit(cache=True, error_model="numpy")
def rk4_step(x1: float, x2: float, x3: float, t: float, h: float, u1: float, u2: float,
             fa1: float, ta1: float, fa2: float, ta2: float, loss1: float = 0.0, loss2: float = 0.0) -> tuple:
    """One classical RK4 step of (2) under zero-order-hold inputs ``u``.

    The actuator faults (:func:`actuator_fault`) are evaluated at each stage
    time, so a fault that starts inside the step is seen by the later stages.
    """
    f1, f2 = actuator_fault(t, u1, fa1, ta1, loss1), actuator_fault(t, u2, fa2, ta2, loss2)
    a1, a2, a3 = rhs(x1, x2, x3, u1, u2, f1, f2)
    th = t + 0.5 * h
    f1, f2 = actuator_fault(th, u1, fa1, ta1, loss1), actuator_fault(th, u2, fa2, ta2, loss2)
    b1, b2, b3 = rhs(x1 + 0.5 * h * a1, x2 + 0.5 * h * a2, x3 + 0.5 * h * a3, u1, u2, f1, f2)
    c1, c2, c3 = rhs(x1 + 0.5 * h * b1, x2 + 0.5 * h * b2, x3 + 0.5 * h * b3, u1, u2, f1, f2)
    f1, f2 = actuator_fault(t + h, u1, fa1, ta1, loss1), actuator_fault(t + h, u2, fa2, ta2, loss2)
    d1, d2, d3 = rhs(x1 + h * c1, x2 + h * c2, x3 + h * c3, u1, u2, f1, f2)
    return (x1 + h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1),
            x2 + h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2),
            x3 + h / 6.0 * (a3 + 2.0 * b3 + 2.0 * c3 + d3))
