"""The scenario: every parameter of a run, with labels, bounds, defaults and checks.

:class:`Scenario` is the single source of truth shared by the library, the
figures and the dashboard (whose widgets take their labels from the parameters).
"""
from __future__ import annotations

import numbers

import param

from .fault_estimation import ESTIMATORS
from .reference import FAMILIES

MAX_SAMPLES = 2_000_000


def _short(x) -> str:
    """A number as short as it is exact: ``100`` for 100.0, ``0.1``, ``1e-05``, ``nan``."""
    text = repr(x)
    return text[:-2] if text.endswith(".0") else text


class ParameterError(ValueError):
    """A rejected value or combination of values; :attr:`names` are the parameters it involves."""

    def __init__(self, message: str, names: tuple[str, ...] = ()):
        super().__init__(message)
        self.names = tuple(names)


class ParameterTypeError(TypeError, ValueError):
    """A value of the wrong type. Also a ``ValueError``, like every other rejected value
    (``param`` itself reports wrong types with ``ValueError``)."""


class Bounded(param.Number):
    """A real number within bounds; errors name the parameter by code name and label.

    Python ints and numpy scalars are stored as Python floats. Bools, complex
    numbers, ``Decimal``, arrays, strings and ``None`` raise
    :class:`ParameterTypeError`; values out of range (NaN included) raise a
    ``ValueError`` stating the whole allowed range.
    """

    _kind, _type, _cast = "a real number", numbers.Real, float     # numpy scalars are Real too

    def __set__(self, obj, val):
        self._validate_value(val, self.allow_None)
        try:
            val = self._cast(val)
        except OverflowError:               # an int beyond float range: out of bounds anyway
            raise self._range_error(val) from None
        super().__set__(obj, val)

    def _validate_value(self, val, allow_None):
        if isinstance(val, bool) or not isinstance(val, self._type):
            raise ParameterTypeError(f"{self.described} must be {self._kind}, "
                                     f"got {type(val).__name__} {val!r}")

    def _validate_bounds(self, val, bounds, inclusive_bounds):
        try:
            super()._validate_bounds(val, bounds, inclusive_bounds)
        except ValueError:
            raise self._range_error(val) from None

    def _range_error(self, val) -> ParameterError:
        (lo, hi), (ilo, ihi) = self.bounds, self.inclusive_bounds
        return ParameterError(f"{self.described} must be in "
                              f"{'[' if ilo else '('}{_short(lo)}, {_short(hi)}{']' if ihi else ')'}, "
                              f"got {_short(val)}", (self.name,))

    @property
    def described(self) -> str:
        """Code name and label, e.g. ``Tf (Desired transfer time T_f [s])``."""
        return f"{self.name} ({self.label})"


class BoundedInteger(Bounded, param.Integer):
    """An integer within bounds: as :class:`Bounded`, floats are rejected too; stored as int."""

    _kind, _type, _cast = "an integer", numbers.Integral, int


def _num(default, lo, hi, label, doc, soft=None, incl=(True, True), step=None):
    return Bounded(default, bounds=(lo, hi), softbounds=soft, inclusive_bounds=incl, step=step,
                   label=label, doc=doc)


class Scenario(param.Parameterized):
    """A closed-loop run of the paper's rigid body with step actuator faults.

    Types and bounds of single parameters are enforced on assignment
    (``ValueError`` naming the parameter and its label, with the allowed
    range); combinations are checked by :meth:`validate`, which
    :func:`ftc_core.simulate` calls.
    """

    # trajectory (9)
    F1_start = _num(1.0, 0.0, 10.0, "Start F1(0)", "F1 = x1 at rest before the transfer (must be > 0).",
                    soft=(0.2, 4.0), incl=(False, True), step=0.05)
    F2_start = _num(2.0, -10.0, 10.0, "Start F2(0)", "F2 = x3 at rest before the transfer.",
                    soft=(-1.0, 5.0), step=0.05)
    F1_target = _num(2.0, 0.0, 10.0, "Target F1(T_f)", "F1 at rest after the transfer (must be > 0).",
                     soft=(0.2, 4.0), incl=(False, True), step=0.05)
    F2_target = _num(2.5, -10.0, 10.0, "Target F2(T_f)", "F2 at rest after the transfer.",
                     soft=(-1.0, 5.0), step=0.05)
    t_start = _num(1.0, 0.0, 100.0, "Transfer start [s]", "Time the transfer starts [s].",
                   soft=(0.0, 10.0), step=0.1)
    Tf = _num(6.0, 0.0, 100.0, "Desired transfer time T_f [s]", "Desired transfer time T_f,des [s].",
              soft=(0.5, 20.0), incl=(False, True), step=0.1)
    Tf_max = _num(15.0, 0.0, 200.0, "Maximum transfer time T_f,max [s]",
                  "Largest acceptable transfer time T_f,max [s].", soft=(1.0, 40.0), incl=(False, True), step=0.5)
    T_end = _num(20.0, 0.0, 1000.0, "Simulated time [s]", "Simulated time [s].",
                 soft=(2.0, 60.0), incl=(False, True), step=1.0)
    Ts = _num(1e-3, 1e-5, 0.05, "Sampling period Ts [s]", "Sampling period of measurements and controller [s].",
              soft=(2e-4, 0.01), step=1e-4)
    T_win = _num(0.1, 0.0, 5.0, "Estimator window T_win [s]",
                 "Window of the algebraic estimators, eq. (1) [s] (>= 2 Ts).",
                 soft=(0.01, 0.5), incl=(False, True), step=0.005)
    # tracking law (13)-(14)
    K1 = _num(2.0, 0.0, 100.0, "Gain K1", "Gain of (13): e1' = -K1 e1.", soft=(0.0, 20.0), step=0.1)
    K2 = _num(3.0, 0.0, 100.0, "Gain K2", "Damping gain of (14): e2'' + K2 e2' + K3 e2 = 0.",
              soft=(0.0, 20.0), step=0.1)
    K3 = _num(2.25, 0.0, 1000.0, "Gain K3", "Stiffness gain of (14).", soft=(0.0, 50.0), step=0.1)
    # saturation (4)-(5) and security margins
    S1 = _num(1.0, 0.0, 10.0, "Saturation S1 of u1", "Saturation limit of u1, (4).",
              soft=(0.1, 3.0), incl=(False, True), step=0.05)
    S2 = _num(0.6, 0.0, 10.0, "Saturation S2 of u2", "Saturation limit of u2, (4).",
              soft=(0.1, 3.0), incl=(False, True), step=0.05)
    eps1 = _num(0.05, 0.0, 10.0, "Margin ε1 of u1", "Security margin of u1 (< S1).", soft=(0.0, 0.5), step=0.01)
    eps2 = _num(0.05, 0.0, 10.0, "Margin ε2 of u2", "Security margin of u2 (< S2).", soft=(0.0, 0.5), step=0.01)
    # step faults (6)
    fa1 = _num(0.3, -10.0, 10.0, "Fault amplitude F_a,1", "Amplitude F_a,1 of the step fault on actuator 1.",
               soft=(-1.0, 1.0), step=0.01)
    ta1 = _num(4.0, 0.0, 1000.0, "Fault time T_a,1 [s]", "Time T_a,1 of the fault on actuator 1 [s].",
               soft=(0.0, 20.0), step=0.1)
    fa2 = _num(-0.2, -10.0, 10.0, "Fault amplitude F_a,2", "Amplitude F_a,2 of the step fault on actuator 2.",
               soft=(-0.6, 0.6), step=0.01)
    ta2 = _num(10.0, 0.0, 1000.0, "Fault time T_a,2 [s]", "Time T_a,2 of the fault on actuator 2 [s].",
               soft=(0.0, 20.0), step=0.1)
    loss1 = _num(0.0, 0.0, 1.0, "Loss of effectiveness of u1 (from T_a,1)",
                 "Loss of effectiveness of actuator 1 from T_a,1: it delivers (1 - loss1) u1, "
                 "the additive fault -loss1 u1 (Section 4).", incl=(True, False), step=0.01)
    loss2 = _num(0.0, 0.0, 1.0, "Loss of effectiveness of u2 (from T_a,2)",
                 "Loss of effectiveness of actuator 2 from T_a,2: it delivers (1 - loss2) u2.",
                 incl=(True, False), step=0.01)
    # measurement and estimation
    noise = _num(0.01, 0.0, 1.0, "Measurement noise ±", "Half-width of the uniform measurement noise on x1, x2, x3.",
                 soft=(0.0, 0.05), step=0.001)
    seed = BoundedInteger(0, bounds=(0, 2**32 - 1), label="Noise seed", doc="Seed of the measurement noise.")
    replan = param.Boolean(False, label="Replanning (adapted reference from t_r)",
                           doc="Classify detected faults online and switch to the adapted "
                               "reference at the replanning instant t_r (Section 6).")
    ftc = param.Boolean(True, label="Fault compensation (FTC)",
                        doc="Compensate the estimated faults in (15); False runs the same loop without.")
    estimator = param.Selector(default="kernel", objects=list(ESTIMATORS), label="Fault estimator form",
                               doc="Fault estimator: a discrete form of (10)-(11), 'kernel' (one kernel for "
                                   "every term), 'literal' (shows the algebraic loop), 'jacobi1' (the Jacobi "
                                   "N = 1 differentiator: less delay, more noise) or 'savgol' (Savitzky-Golay "
                                   "slope at the newest sample: the shortest delay, most noise); or 'ekf' (an extended "
                                   "Kalman filter on the state and the faults, as fast as 'kernel').")
    family = param.Selector(default="bezier", objects=list(FAMILIES), label="Reference family",
                            doc="Shape of the rest-to-rest reference: 'bezier' (9) or 'quintic' "
                                "(C2: u* does not jump at the start).")

    def copy(self, **changes) -> "Scenario":
        """A new scenario with the same values, except ``changes``."""
        values = {k: v for k, v in self.param.values().items() if k != "name"}
        return Scenario(**{**values, **changes})

    def validate(self) -> None:
        """Check combinations of parameters; raise ``ValueError`` naming them and their labels."""
        for i in (1, 2):
            S, eps = getattr(self, f"S{i}"), getattr(self, f"eps{i}")
            if not eps < S:
                self._reject(f"eps{i} must be in [0, S{i}) = [0, {_short(S)}), got eps{i} = {_short(eps)}",
                             f"eps{i}", f"S{i}")
        if self.T_win < 2 * self.Ts * (1 - 1e-9):
            self._reject(f"T_win must be >= 2*Ts = {_short(2 * self.Ts)} s, got T_win = {_short(self.T_win)} s",
                         "T_win", "Ts")
        if self.t_start + self.Tf > self.T_end:
            self._reject(f"t_start + Tf must be <= T_end = {_short(self.T_end)} s, "
                         f"got t_start + Tf = {_short(self.t_start + self.Tf)} s", "t_start", "Tf", "T_end")
        if self.Tf > self.Tf_max:
            self._reject(f"Tf must be <= Tf_max = {_short(self.Tf_max)} s, got Tf = {_short(self.Tf)} s",
                         "Tf", "Tf_max")
        if self.T_end / self.Ts > MAX_SAMPLES:
            self._reject(f"T_end/Ts must be <= {MAX_SAMPLES} samples, got {self.T_end / self.Ts:.0f} "
                         f"with T_end = {_short(self.T_end)} s, Ts = {_short(self.Ts)} s", "T_end", "Ts")

    def _reject(self, message: str, *names: str) -> None:
        """Raise :class:`ParameterError` ``(message)`` followed by the labels of ``names``."""
        legend = "; ".join(f"{n}: {self.param[n].label}" for n in names)
        raise ParameterError(f"{message} ({legend})", names)
