"""The scenario: every parameter of a run, with bounds, defaults and checks.

:class:`Scenario` is the single source of truth shared by the library, the
figures and the dashboard.
"""
from __future__ import annotations

import param

from .fault_estimation import ESTIMATORS
from .reference import FAMILIES

MAX_SAMPLES = 2_000_000


class Bounded(param.Number):
    """A number whose out-of-range error states the whole allowed range."""

    def _validate_bounds(self, val, bounds, inclusive_bounds):
        try:
            super()._validate_bounds(val, bounds, inclusive_bounds)
        except ValueError:
            (lo, hi), (ilo, ihi) = bounds, inclusive_bounds
            raise ValueError(f"{self.name} must be in "
                             f"{'[' if ilo else '('}{lo:g}, {hi:g}{']' if ihi else ')'}, got {val!r}") from None


def _num(default, lo, hi, doc, soft=None, incl=(True, True), step=None):
    return Bounded(default, bounds=(lo, hi), softbounds=soft, inclusive_bounds=incl, step=step, doc=doc)


class Scenario(param.Parameterized):
    """A closed-loop run of the paper's rigid body with step actuator faults.

    Bounds of single parameters are enforced on assignment (``ValueError``
    naming the parameter and bound); combinations are checked by
    :meth:`validate`, which :func:`ftc_core.simulate` calls.
    """

    # trajectory (9)
    F1_start = _num(1.0, 0.0, 10.0, "F1 = x1 at rest before the transfer (must be > 0).",
                    soft=(0.2, 4.0), incl=(False, True), step=0.05)
    F2_start = _num(2.0, -10.0, 10.0, "F2 = x3 at rest before the transfer.", soft=(-1.0, 5.0), step=0.05)
    F1_target = _num(2.0, 0.0, 10.0, "F1 at rest after the transfer (must be > 0).",
                     soft=(0.2, 4.0), incl=(False, True), step=0.05)
    F2_target = _num(2.5, -10.0, 10.0, "F2 at rest after the transfer.", soft=(-1.0, 5.0), step=0.05)
    t_start = _num(1.0, 0.0, 100.0, "Time the transfer starts [s].", soft=(0.0, 10.0), step=0.1)
    Tf = _num(6.0, 0.0, 100.0, "Desired transfer time T_f,des [s].", soft=(0.5, 20.0),
              incl=(False, True), step=0.1)
    Tf_max = _num(15.0, 0.0, 200.0, "Largest acceptable transfer time T_f,max [s].",
                  soft=(1.0, 40.0), incl=(False, True), step=0.5)
    T_end = _num(20.0, 0.0, 1000.0, "Simulated time [s].", soft=(2.0, 60.0), incl=(False, True), step=1.0)
    Ts = _num(1e-3, 1e-5, 0.05, "Sampling period of measurements and controller [s].",
              soft=(2e-4, 0.01), step=1e-4)
    T_win = _num(0.1, 0.0, 5.0, "Window of the algebraic estimators, eq. (1) [s] (>= 2 Ts).",
                 soft=(0.01, 0.5), incl=(False, True), step=0.005)
    # tracking law (13)-(14)
    K1 = _num(2.0, 0.0, 100.0, "Gain of (13): e1' = -K1 e1.", soft=(0.0, 20.0), step=0.1)
    K2 = _num(3.0, 0.0, 100.0, "Damping gain of (14): e2'' + K2 e2' + K3 e2 = 0.", soft=(0.0, 20.0), step=0.1)
    K3 = _num(2.25, 0.0, 1000.0, "Stiffness gain of (14).", soft=(0.0, 50.0), step=0.1)
    # saturation (4)-(5) and security margins
    S1 = _num(1.0, 0.0, 10.0, "Saturation limit of u1, (4).", soft=(0.1, 3.0), incl=(False, True), step=0.05)
    S2 = _num(0.6, 0.0, 10.0, "Saturation limit of u2, (4).", soft=(0.1, 3.0), incl=(False, True), step=0.05)
    eps1 = _num(0.05, 0.0, 10.0, "Security margin of u1 (< S1).", soft=(0.0, 0.5), step=0.01)
    eps2 = _num(0.05, 0.0, 10.0, "Security margin of u2 (< S2).", soft=(0.0, 0.5), step=0.01)
    # step faults (6)
    fa1 = _num(0.3, -10.0, 10.0, "Amplitude F_a,1 of the step fault on actuator 1.", soft=(-1.0, 1.0), step=0.01)
    ta1 = _num(4.0, 0.0, 1000.0, "Time T_a,1 of the fault on actuator 1 [s].", soft=(0.0, 20.0), step=0.1)
    fa2 = _num(-0.2, -10.0, 10.0, "Amplitude F_a,2 of the step fault on actuator 2.", soft=(-0.6, 0.6), step=0.01)
    ta2 = _num(10.0, 0.0, 1000.0, "Time T_a,2 of the fault on actuator 2 [s].", soft=(0.0, 20.0), step=0.1)
    loss1 = Bounded(0.0, bounds=(0.0, 1.0), inclusive_bounds=(True, False), step=0.01,
                    doc="Loss of effectiveness of actuator 1 from T_a,1: it delivers (1 - loss1) u1, "
                        "the additive fault -loss1 u1 (Section 4).")
    loss2 = Bounded(0.0, bounds=(0.0, 1.0), inclusive_bounds=(True, False), step=0.01,
                    doc="Loss of effectiveness of actuator 2 from T_a,2: it delivers (1 - loss2) u2.")
    # measurement and estimation
    noise = _num(0.01, 0.0, 1.0, "Half-width of the uniform measurement noise on x1, x2, x3.",
                 soft=(0.0, 0.05), step=0.001)
    seed = param.Integer(0, bounds=(0, 2**32 - 1), doc="Seed of the measurement noise.")
    replan = param.Boolean(False, doc="Classify detected faults online and switch to the adapted "
                                      "reference at the replanning instant t_r (Section 6).")
    ftc = param.Boolean(True, doc="Compensate the estimated faults in (15); False runs the same loop without.")
    estimator = param.Selector(default="kernel", objects=list(ESTIMATORS),
                               doc="Discrete form of (10)-(11): 'kernel' (one kernel for every term) "
                                   "or 'literal' (shows the algebraic loop).")
    family = param.Selector(default="bezier", objects=list(FAMILIES), label="Reference family",
                            doc="Shape of the rest-to-rest reference: 'bezier' (9) or 'quintic' "
                                "(C2: u* does not jump at the start).")

    def copy(self, **changes) -> "Scenario":
        """A new scenario with the same values, except ``changes``."""
        values = {k: v for k, v in self.param.values().items() if k != "name"}
        return Scenario(**{**values, **changes})

    def validate(self) -> None:
        """Check combinations of parameters; raise ``ValueError`` naming them."""
        for i in (1, 2):
            S, eps = getattr(self, f"S{i}"), getattr(self, f"eps{i}")
            if not eps < S:
                raise ValueError(f"eps{i} must be in [0, S{i}) = [0, {S:g}), got eps{i}={eps:g}")
        if self.T_win < 2 * self.Ts * (1 - 1e-9):
            raise ValueError(f"T_win must be >= 2*Ts = {2 * self.Ts:g} s, got T_win={self.T_win:g} s")
        if self.t_start + self.Tf > self.T_end:
            raise ValueError(f"t_start + Tf must be <= T_end = {self.T_end:g} s, "
                             f"got t_start + Tf = {self.t_start + self.Tf:g} s")
        if self.Tf > self.Tf_max:
            raise ValueError(f"Tf must be <= Tf_max = {self.Tf_max:g} s, got Tf={self.Tf:g} s")
        if self.T_end / self.Ts > MAX_SAMPLES:
            raise ValueError(f"T_end/Ts must be <= {MAX_SAMPLES} samples, got {self.T_end / self.Ts:.0f} "
                             f"(T_end={self.T_end:g}, Ts={self.Ts:g})")
