"""The scenario: every parameter of a run, with labels, bounds, defaults and checks.

:class:`Scenario` is the single source of truth shared by the library, the
figures and the dashboard (whose widgets take their labels from the parameters).
"""
from __future__ import annotations

import numbers
from collections.abc import Iterator, Mapping
from functools import lru_cache

import param

from .arguments import require
from .fault_estimation import ESTIMATORS
from .reference import FAMILIES
from .rules import MAX_SAMPLES, RULES, Range, Rule, _short, allowed_range, broken_rule, range_dependencies

__all__ = ["MAX_SAMPLES", "REGISTRIES", "Bounded", "BoundedInteger", "FrozenScenario", "ParameterError",
           "ParameterTypeError", "Registered", "Scenario"]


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
        super().__set__(obj, self.checked(val))

    def checked(self, val):
        """``val`` as this parameter stores it (cast); :class:`ParameterTypeError` for a value of another
        type, :class:`ParameterError` stating the whole allowed range for one out of it (NaN included).
        Checked here, before ``param`` checks it again, for these errors' words: no override of
        ``param``'s private validators."""
        self.check_type(val)
        try:
            val = self._cast(val)
        except OverflowError:               # an int beyond float range: out of bounds anyway
            raise self._range_error(val) from None
        (lo, hi), (ilo, ihi) = self.bounds, self.inclusive_bounds
        if not ((lo < val or (ilo and val == lo)) and (val < hi or (ihi and val == hi))):   # NaN fails both
            raise self._range_error(val)
        return val

    def check_type(self, val) -> None:
        """:class:`ParameterTypeError` unless ``val`` is of this parameter's type (bools are not numbers)."""
        if isinstance(val, bool) or not isinstance(val, self._type):
            raise ParameterTypeError(f"{self.described} must be {self._kind}, "
                                     f"got {type(val).__name__} {val!r}")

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


REGISTRIES: dict[str, Mapping] = {"estimator": ESTIMATORS, "family": FAMILIES}
"""The registry each :class:`Registered` parameter of :class:`Scenario` takes its names and their help from."""


class Registered(param.Selector):
    """A name in a registry of :data:`REGISTRIES` (by the parameter's name), read when needed, not copied
    at import: an entry added later (``ESTIMATORS["mine"] = EstimatorForm(...)``) is a value it accepts,
    an option of the page's select and a line of its help."""

    def __set__(self, obj, val):
        self.choices()
        super().__set__(obj, val)

    def choices(self) -> list[str]:
        """The registry's names now (``objects`` is brought in step with them)."""
        names = list(REGISTRIES[self.name])
        if names != list(self.objects):
            self.objects = names
        return names

    def checked(self, val):
        """``val`` if it is a name of the registry now; param's ``ValueError`` naming the parameter otherwise."""
        self.choices()
        self._validate(val)              # param's private check, as _checked_value's (pinned, canaried)
        return val

    def help(self) -> str:
        """``doc`` followed by each name with its entry's ``description``."""
        entries = (f"'{n}' ({e.description})" if getattr(e, "description", "") else f"'{n}'"
                   for n, e in REGISTRIES[self.name].items())
        return f"{self.doc} {'; '.join(entries)}."


def _num(default, lo, hi, label, doc, soft=None, incl=(True, True), step=None):
    return Bounded(default, bounds=(lo, hi), softbounds=soft, inclusive_bounds=incl, step=step,
                   label=label, doc=doc)


class Scenario(param.Parameterized):
    """A closed-loop run of the paper's rigid body with step actuator faults.

    Types and bounds of single parameters are enforced on assignment
    (``ValueError`` naming the parameter and its label, with the allowed
    range); combinations are checked by :meth:`validate`, which
    :func:`ftc_core.simulate` calls, from the table :attr:`rules`
    (:mod:`ftc_core.rules`), which also gives each parameter's range given
    the others (:meth:`allowed_range`).
    """

    rules: tuple[Rule, ...] = RULES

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
    estimator = Registered(default="kernel", objects=list(ESTIMATORS), label="Fault estimator form",
                           doc="Fault estimator: a discrete form of (10)-(11) or a recursive estimator, one of "
                               "ftc_core.ESTIMATORS:")
    family = Registered(default="bezier", objects=list(FAMILIES), label="Reference family",
                        doc="Shape of the rest-to-rest reference, one of ftc_core.FAMILIES:")

    def values(self) -> dict:
        """The parameter values by name, without ``name`` (``param.values()`` costs three times more)."""
        return {name: getattr(self, name) for name in _names(type(self))}

    @classmethod
    def defaults(cls) -> dict:
        """The default value of every parameter, without ``name``."""
        return {k: p.default for k, p in cls.param.objects("existing").items() if k != "name"}

    @classmethod
    def label_of(cls, name: str) -> str:
        """The label of parameter ``name`` (as the page shows it), or ``name`` if it has none."""
        return cls.param[name].label or name

    def frozen(self, rules: tuple[Rule, ...] | None = None) -> "FrozenScenario":
        """The values, checked against ``rules`` (default :attr:`rules`, as :meth:`validate`) and frozen:
        what :func:`ftc_core.simulate` computes from without checking again. Raise
        :class:`ParameterError` as :meth:`check` does; the bounds of each value were checked on assignment."""
        values = self.values()
        self.check(values, rules)
        return FrozenScenario._of_checked(values)

    def copy(self, **changes) -> "Scenario":
        """A new scenario with the same values, except ``changes``."""
        values = {k: v for k, v in self.param.values().items() if k != "name"}
        return Scenario(**{**values, **changes})

    def validate(self) -> None:
        """Check combinations of parameters (:attr:`rules`); raise :class:`ParameterError` naming them
        and their labels."""
        self.check(self.values())

    @classmethod
    def check(cls, values: Mapping, rules: tuple[Rule, ...] | None = None) -> None:
        """Raise :class:`ParameterError` for the first of ``rules`` (default :attr:`rules`) that ``values``
        break: its message followed by the labels of the parameters it names."""
        rule = broken_rule(values, cls.rules if rules is None else rules)
        if rule is not None:
            legend = "; ".join(f"{n}: {cls.label_of(n)}" for n in rule.names)
            raise ParameterError(f"{rule.message(values)} ({legend})", rule.names)

    @classmethod
    def allowed_range(cls, name: str, values: Mapping, rules: tuple[Rule, ...] | None = None) -> Range:
        """The :class:`~ftc_core.rules.Range` ``(lo, hi, lo_inclusive, hi_inclusive)`` that ``rules``
        (default :attr:`rules`) leave parameter ``name`` given the other ``values``; its own bounds
        (``Scenario.param[name].bounds``) are not included."""
        return allowed_range(name, values, cls.rules if rules is None else rules)

    @classmethod
    def range_dependencies(cls, name: str | None = None, rules: tuple[Rule, ...] | None = None) -> tuple[str, ...]:
        """The other parameters the range of ``name`` depends on; without ``name``, every parameter
        some other parameter's range depends on."""
        return range_dependencies(name, cls.rules if rules is None else rules)


@lru_cache(maxsize=8)
def _names(cls: type) -> tuple[str, ...]:
    """The parameter names of ``cls`` but ``name``, in the order ``param.values()`` gives them."""
    return tuple(n for n in cls.param.values() if n != "name")


@lru_cache(maxsize=8)
def _parameters(cls: type) -> dict:
    """The parameters of ``cls`` by name, but ``name``."""
    return {n: cls.param[n] for n in _names(cls)}


def _checked_value(name: str, value):
    """``value`` as ``Scenario.<name> = value`` would store it; the same error if it would refuse it."""
    p = _parameters(Scenario).get(name)
    if p is None:
        raise ParameterError(f"{name!r} is not a parameter of Scenario", (name,))
    if isinstance(p, (Bounded, Registered)):
        return p.checked(value)
    # param's private Parameter._validate: no public call checks a value without setting it on an instance
    # (a Scenario's construction); param>=2.1,<2.6 pinned in pyproject.toml (tested on 2.5.0), canary:
    # tests/test_scenario.py::test_canary_param_privates_the_scenario_uses
    p._validate(value)
    return value


class FrozenScenario(Mapping):
    """The checked values of a :class:`Scenario`, frozen: read by name (``fs["Tf"]``) or as attributes
    (``fs.Tf``); :meth:`scenario` builds a :class:`Scenario` of them.

    :func:`ftc_core.simulate` and :func:`ftc_core.classify` compute from one without checking again,
    so building one checks what a ``Scenario`` would: each value's type and bounds, then
    :attr:`Scenario.rules` (the same :class:`ParameterError`); a rule is checked when all of its
    parameters are given (a record may hold some values only). :meth:`Scenario.frozen` checks the
    rules only. A mapping, not a ``Scenario``: a ``Scenario`` costs about a millisecond to build
    (``param``'s constructor), a few percent of a run; this costs a few microseconds per value.

    Parameters
    ----------
    values : mapping
        Parameter values by name (``name`` is ignored).
    rules : tuple of Rule, optional
        The combination rules to check instead of :attr:`Scenario.rules` (an application's own, which
        extend them, as :meth:`Scenario.frozen` takes).
    """

    __slots__ = ("_values",)

    def __init__(self, values: Mapping, rules: tuple[Rule, ...] | None = None):
        values = {k: _checked_value(k, v) for k, v in values.items() if k != "name"}
        rules = Scenario.rules if rules is None else rules
        Scenario.check(values, tuple(r for r in rules if all(n in values for n in r.names)))
        object.__setattr__(self, "_values", values)

    @classmethod
    def _of_checked(cls, values: dict) -> "FrozenScenario":
        """A frozen scenario of ``values`` that passed the checks already (not copied: not to be changed)."""
        frozen = object.__new__(cls)
        object.__setattr__(frozen, "_values", values)
        return frozen

    def __getitem__(self, name: str):
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __getattr__(self, name: str):
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(f"{type(self).__name__} has no parameter {name!r}") from None

    def __setattr__(self, name: str, value) -> None:
        raise AttributeError(f"a frozen scenario refuses changes (got {name} = {value!r:.40}): "
                             f"use .scenario({name}=...) for a new Scenario")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"a frozen scenario refuses changes (del {name})")

    def __hash__(self) -> int:
        return hash(frozenset(self._values.items()))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._values!r})"

    def __reduce__(self):                     # pickle and copy by the values (setattr refuses), checked once
        return type(self)._of_checked, (self._values,)

    def frozen(self) -> "FrozenScenario":
        """Itself (as :meth:`Scenario.frozen`, without checking again)."""
        return self

    def lacking(self) -> tuple[str, ...]:
        """The parameters of :class:`Scenario` it does not hold (a record may hold some only)."""
        names = _names(Scenario)
        return () if len(self._values) == len(names) else tuple(n for n in names if n not in self._values)

    def copy(self, **changes) -> "FrozenScenario":
        """A frozen scenario with the same values, except ``changes`` (checked as the constructor does)."""
        return FrozenScenario({**self._values, **changes})

    def scenario(self, **changes) -> Scenario:
        """A new (mutable) :class:`Scenario` with these values, except ``changes``."""
        return Scenario(**{**self._values, **changes})


def checked(scenario: Scenario | FrozenScenario, rules: tuple[Rule, ...] | None = None) -> FrozenScenario:
    """``scenario`` as the library's functions take it: a :class:`Scenario` checked once against
    ``rules`` (default :attr:`Scenario.rules`; :meth:`Scenario.frozen`), a :class:`FrozenScenario`
    as it is; complete.

    Raises
    ------
    TypeError
        Naming ``scenario``, if it is of another type.
    ParameterError
        Naming the parameters that are out of range or inconsistent, or that it lacks.
    """
    require("scenario", scenario, (Scenario, FrozenScenario))
    s = scenario.frozen(rules) if isinstance(scenario, Scenario) else scenario
    if s.lacking():
        raise ParameterError(f"scenario must hold every parameter of Scenario, lacks {', '.join(s.lacking())}",
                             s.lacking())
    return s
