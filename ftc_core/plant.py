"""The rigid body (2) under actuator faults, integrated over one sample.

States ``x = (x1, x2, x3)`` are angular velocities about the principal axes;
the flat outputs are ``F1 = x1`` and ``F2 = x3``. The coefficients come from
:class:`ftc_core.model.RigidBody` (``mc = body.coef``), the faults from
:class:`ftc_core.faults.FaultModel` (``F = faults.packed``).
"""
from __future__ import annotations

from numba import njit

from .faults import fault_affine, next_switch
from .model import C1, C2, C3, IM1, IM2, IM3


@njit(cache=True, error_model="numpy")
def rhs(mc, x1: float, x2: float, x3: float, u1: float, u2: float, f1: float, f2: float) -> tuple:
    """Right-hand side of (2) for inputs ``u`` and additive faults ``f``."""
    return ((mc[C1] * x2 * x3 + u1 + f1) * mc[IM1],
            (mc[C2] * x1 * x3 + u2 + f2) * mc[IM2],
            (mc[C3] * x1 * x2) * mc[IM3])


@njit(cache=True, error_model="numpy", inline="always")   # inlined: a call per step cost 12 %
def _rk4(mc, F, x1, x2, x3, t, h, u1, u2):
    """One classical RK4 step of (2) on ``[t, t + h]``, inside which no fault switches."""
    f10, df1 = fault_affine(F, 0, t, u1)
    f20, df2 = fault_affine(F, 1, t, u2)
    return _rk4_affine(mc, x1, x2, x3, h, u1, u2, f10, df1, f20, df2)


@njit(cache=True, error_model="numpy", inline="always")
def _rk4_affine(mc, x1, x2, x3, h, u1, u2, f10, df1, f20, df2):
    """:func:`_rk4` with the faults ``f_i(t + s) = f_i0 + df_i s`` over the step already known."""
    a1, a2, a3 = rhs(mc, x1, x2, x3, u1, u2, f10, f20)
    f1, f2 = f10 + 0.5 * h * df1, f20 + 0.5 * h * df2
    b1, b2, b3 = rhs(mc, x1 + 0.5 * h * a1, x2 + 0.5 * h * a2, x3 + 0.5 * h * a3, u1, u2, f1, f2)
    c1, c2, c3 = rhs(mc, x1 + 0.5 * h * b1, x2 + 0.5 * h * b2, x3 + 0.5 * h * b3, u1, u2, f1, f2)
    d1, d2, d3 = rhs(mc, x1 + h * c1, x2 + h * c2, x3 + h * c3, u1, u2, f10 + h * df1, f20 + h * df2)
    return (x1 + h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1),
            x2 + h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2),
            x3 + h / 6.0 * (a3 + 2.0 * b3 + 2.0 * c3 + d3))


@njit(cache=True, error_model="numpy")
def rk4_step(mc, F, x1: float, x2: float, x3: float, t: float, h: float, u1: float, u2: float) -> tuple:
    """Integrate (2) from ``t`` to ``t + h`` under zero-order-hold inputs ``u``.

    A fault that starts inside the step switches exactly at its time ``T_a``:
    the step is split there into RK4 steps on ``[t, T_a]`` (fault off) and
    ``[T_a, t + h]`` (fault on). A fault starting at ``t`` acts on the whole step.
    """
    t_end = t + h
    while True:
        ts = next_switch(F, t, t_end)
        x1, x2, x3 = _rk4(mc, F, x1, x2, x3, t, ts - t, u1, u2)
        if ts >= t_end:
            return x1, x2, x3
        t = ts


@njit(cache=True, error_model="numpy", inline="always")
def rk4_sample(mc, F, x1: float, x2: float, x3: float, t: float, h: float, u1: float, u2: float,
               split: bool) -> tuple:
    """:func:`rk4_step`, also returning the faults ``f_a,1, f_a,2`` at ``t`` (as
    :func:`~ftc_core.faults.fault_value`), from one pass over the terms per actuator.

    ``split`` tells whether a fault time falls inside ``(t, t + h)``; the closed loop knows
    it from the sorted fault times, so a step without a switch skips the search.
    """
    f10, df1 = fault_affine(F, 0, t, u1)
    f20, df2 = fault_affine(F, 1, t, u2)
    fa1, fa2 = f10 + df1 * (t - t), f20 + df2 * (t - t)
    if split:
        x1, x2, x3 = rk4_step(mc, F, x1, x2, x3, t, h, u1, u2)
    else:
        x1, x2, x3 = _rk4_affine(mc, x1, x2, x3, (t + h) - t, u1, u2, f10, df1, f20, df2)
    return x1, x2, x3, fa1, fa2
