"""The actuator fault model: what each actuator delivers, from which time on.

Every fault is written as the additive fault ``f_a,i`` of (2) (Section 4: a
multiplicative fault is an additive one). One :class:`FaultModel` holds all
fault terms of a run, packed once into an array that the compiled plant and
loop take as one argument. Kinds:

``"step"``
    ``f = F_a sigma(t - T_a)``, the step (6).
``"loss"``
    loss of effectiveness: the actuator delivers ``(1 - F_a) u``, so ``f = -F_a u``.
``"drift"``
    ``f = F_a (t - T_a)`` from ``T_a`` on (a ramp of slope ``F_a``).
``"stuck"``
    the actuator is stuck at ``F_a``: it delivers ``F_a`` whatever ``u``, ``f = F_a - u``.

A new kind is one entry of :data:`KINDS` and one branch of :func:`fault_affine`.
A term is active from its time ``T_a`` on; the plant integrates across ``T_a``
by splitting the integration step there (:func:`ftc_core.plant.rk4_step`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

KINDS = {"step": 0, "loss": 1, "drift": 2, "stuck": 3}
STEP, LOSS, DRIFT, STUCK = (KINDS[k] for k in ("step", "loss", "drift", "stuck"))
# columns of FaultModel.packed
ACTUATOR, KIND, AMPLITUDE, TIME = range(4)


@dataclass(frozen=True)
class ActuatorFault:
    """One fault term on one actuator.

    Attributes
    ----------
    actuator : 1 or 2
    kind : one of :data:`KINDS`
    amplitude : ``F_a`` (step height, loss fraction, drift slope or stuck value)
    time : ``T_a`` [s], from which the term acts
    """

    actuator: int
    kind: str
    amplitude: float
    time: float

    def __post_init__(self):
        if self.actuator not in (1, 2):
            raise ValueError(f"actuator must be 1 or 2, got {self.actuator!r}")
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {tuple(KINDS)}, got {self.kind!r}")
        if not (np.isfinite(self.amplitude) and np.isfinite(self.time)):
            raise ValueError(f"amplitude and time must be finite, got {self.amplitude!r}, {self.time!r}")


@dataclass(frozen=True)
class FaultModel:
    """All fault terms of a run.

    Attributes
    ----------
    terms : tuple of ActuatorFault
    packed : (m, 4) read-only array
        Per term: actuator index (0 or 1), kind code, amplitude, time.
    """

    terms: tuple = ()

    @property
    def packed(self) -> np.ndarray:
        rows = [(f.actuator - 1, KINDS[f.kind], f.amplitude, f.time) for f in self.terms]
        out = np.array(rows, dtype=float).reshape(len(rows), 4)
        out.setflags(write=False)
        return out

    @classmethod
    def from_scenario(cls, scenario) -> "FaultModel":
        """The scenario's faults: per actuator ``i`` the step ``fa_i`` and the loss ``loss_i``, both
        from ``ta_i`` (terms of zero amplitude are left out)."""
        s = scenario
        terms = [ActuatorFault(i, kind, getattr(s, f"{name}{i}"), getattr(s, f"ta{i}"))
                 for i in (1, 2) for kind, name in (("step", "fa"), ("loss", "loss"))]
        return cls(tuple(f for f in terms if f.amplitude != 0.0))


@njit(cache=True, error_model="numpy")
def fault_affine(F: np.ndarray, i: int, t0: float, u: float) -> tuple:
    """The fault on actuator ``i`` (0 or 1) over a (sub)step from ``t0`` on, with input ``u`` held and
    the terms with ``T_a <= t0`` active, as ``f(t) = f0 + df (t - t0)``: one pass over the terms
    serves every stage of an integration step. The only place that knows what each kind does."""
    f0, df = 0.0, 0.0
    for r in range(F.shape[0]):
        if F[r, ACTUATOR] != i or F[r, TIME] > t0:
            continue
        kind, A = F[r, KIND], F[r, AMPLITUDE]
        if kind == STEP:                     # (6)
            f0 += A
        elif kind == LOSS:                   # delivers (1 - A) u
            f0 -= A * u
        elif kind == DRIFT:                  # A (t - T_a)
            f0 += A * (t0 - F[r, TIME])
            df += A
        else:                                # STUCK: delivers A
            f0 += A - u
    return f0, df


@njit(cache=True, error_model="numpy")
def fault_value(F: np.ndarray, i: int, t: float, u: float, t_on: float) -> float:
    """Additive fault ``f_a,i`` on actuator ``i`` (0 or 1) at time ``t`` for input ``u``, the terms
    with ``T_a <= t_on`` active (the plant passes the start of the (sub)step being integrated, so a
    term never switches inside one)."""
    f0, df = fault_affine(F, i, t_on, u)
    return f0 + df * (t - t_on)


@njit(cache=True, error_model="numpy")
def next_switch(F: np.ndarray, t0: float, t1: float) -> float:
    """Earliest fault time in the open interval ``(t0, t1)``, or ``t1`` if there is none."""
    out = t1
    for r in range(F.shape[0]):
        if t0 < F[r, TIME] < out:
            out = F[r, TIME]
    return out
