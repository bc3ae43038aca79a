"""Scenario: defaults of the paper, labels, types and single-parameter bounds, combined checks."""
import decimal
import math

import numpy as np
import param
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ftc_core import Scenario
from ftc_core.scenario import ParameterError

NAMES = [n for n in Scenario.param if n != "name"]
REAL = [n for n in NAMES if isinstance(Scenario.param[n], param.Number)
        and not isinstance(Scenario.param[n], param.Integer)]
FUZZ = settings(max_examples=150, deadline=None)


def _described(name):
    return f"{name} ({Scenario.param[name].label})"


def test_defaults_are_the_papers_example():
    # Section 4-5: F(0) = (1, 2), Tf,des = 6 s, Tf,max = 15 s, T_win = 0.1, S = (1, 0.6), noise +-0.01
    s = Scenario()
    assert (s.F1_start, s.F2_start, s.Tf, s.Tf_max, s.T_win) == (1.0, 2.0, 6.0, 15.0, 0.1)
    assert (s.S1, s.S2, s.noise) == (1.0, 0.6, 0.01)
    assert (s.ftc, s.estimator) == (True, "kernel")
    s.validate()


@pytest.mark.parametrize("name", NAMES)
def test_every_parameter_has_its_own_label_and_doc(name):
    p = Scenario.param[name]
    assert p.label != param.parameterized.label_formatter(name), "label not set: param derived it from the name"
    assert p.doc


@pytest.mark.parametrize("name, value", [("F1_start", 0.0), ("F1_target", -1.0), ("Tf", 0.0), ("T_win", 0.0),
                                         ("S1", 0.0), ("Ts", 1.0), ("noise", -0.1), ("T_end", 5000.0)])
def test_single_bounds_enforced_on_assignment(name, value):
    s = Scenario()
    with pytest.raises(ValueError, match=name):
        setattr(s, name, value)
    with pytest.raises(ValueError, match=name):
        Scenario(**{name: value})


def test_estimator_must_be_known():
    with pytest.raises(ValueError, match="estimator"):
        Scenario(estimator="spline")


@pytest.mark.parametrize("kwargs, match, named", [
    (dict(eps1=1.0), r"eps1 must be in \[0, S1\) = \[0, 1\), got eps1 = 1", ("eps1", "S1")),
    (dict(eps2=0.7), r"eps2", ("eps2", "S2")),
    (dict(T_win=0.001), r"T_win must be >= 2\*Ts", ("T_win", "Ts")),
    (dict(t_start=15.0), r"t_start \+ Tf must be <= T_end = 20 s", ("t_start", "Tf", "T_end")),
    (dict(Tf=16.0, T_end=30.0), r"Tf must be <= Tf_max = 15 s, got Tf = 16 s", ("Tf", "Tf_max")),
    (dict(T_end=1000.0, Ts=1e-5), r"T_end/Ts", ("T_end", "Ts"))])
def test_validate_checks_combinations_naming_the_labels(kwargs, match, named):
    with pytest.raises(ValueError, match=match) as info:
        Scenario(**kwargs).validate()
    for name in named:
        assert f"{name}: {Scenario.param[name].label}" in str(info.value)


@pytest.mark.parametrize("name, value, message", [
    ("Tf", 0.0, r"^Tf \(Desired transfer time T_f \[s\]\) must be in \(0, 100\], got 0$"),
    ("F1_target", -1.0, r"^F1_target \(Target F1\(T_f\)\) must be in \(0, 10\], got -1$"),
    ("loss2", 1.0, r"^loss2 \(Loss of effectiveness of u2 \(from T_a,2\)\) must be in \[0, 1\), got 1$"),
    ("Ts", 1e-6, r"must be in \[1e-05, 0.05\], got 1e-06$"),
    ("fa1", float("nan"), r"^fa1 \(Fault amplitude F_a,1\) must be in \[-10, 10\], got nan$"),
    ("seed", -1, r"^seed \(Noise seed\) must be in \[0, 4294967295\], got -1$"),
])
def test_out_of_range_message_names_the_label_and_states_the_whole_range(name, value, message):
    with pytest.raises(ValueError, match=message):
        Scenario(**{name: value})


NOT_REAL = st.one_of(
    st.booleans(), st.builds(np.bool_, st.booleans()), st.complex_numbers(), st.decimals(), st.text(max_size=5),
    st.none(), st.floats().map(np.array), st.integers(-5, 5).map(np.array), st.lists(st.floats(), max_size=2))


@FUZZ
@given(name=st.sampled_from(REAL), value=NOT_REAL)
def test_real_parameters_reject_other_types_by_name(name, value):
    s = Scenario()
    before = getattr(s, name)
    for attempt in (lambda: setattr(s, name, value), lambda: Scenario(**{name: value})):
        with pytest.raises(TypeError) as info:
            attempt()
        assert isinstance(info.value, ValueError)            # caught like any other rejected value
        assert str(info.value).startswith(f"{_described(name)} must be a real number")
    assert getattr(s, name) == before


def _inside(p, v):
    (lo, hi), (ilo, ihi) = p.bounds, p.inclusive_bounds
    return (lo <= v if ilo else lo < v) and (v <= hi if ihi else v < hi)


REAL_NUMBERS = st.one_of(st.floats(), st.integers(), st.floats().map(np.float64), st.floats(width=32).map(np.float32),
                         st.integers(-2**63, 2**63 - 1).map(np.int64))


@FUZZ
@given(name=st.sampled_from(REAL), value=REAL_NUMBERS)
@example(name="Ts", value=np.float32(1e-5))          # just below the bound once a Python float (a fuzz find)
def test_real_parameters_take_numbers_as_python_floats_within_bounds(name, value):
    p, s = Scenario.param[name], Scenario()
    # the bounds hold for the Python float the parameter stores: float32(1e-5) is 9.99999975e-06 < 1e-5,
    # though NumPy compares it with 1e-5 in float32, where the two are equal
    if math.isfinite(value) and _inside(p, float(value)):
        setattr(s, name, value)
        assert type(getattr(s, name)) is float and getattr(s, name) == float(value)
    else:
        with pytest.raises(ValueError) as info:
            setattr(s, name, value)
        assert str(info.value).startswith(f"{_described(name)} must be in ")


@pytest.mark.parametrize("value", [True, 1.0, 2.5, np.float64(3.0), "3", None, decimal.Decimal(3)])
def test_seed_rejects_bools_and_floats_by_name(value):
    with pytest.raises(TypeError, match=r"^seed \(Noise seed\) must be an integer"):
        Scenario(seed=value)


@FUZZ
@given(st.one_of(st.integers(0, 2**32 - 1), st.integers(0, 2**32 - 1).map(np.uint32)))
def test_seed_takes_integers_as_python_ints(value):
    s = Scenario(seed=value)
    assert type(s.seed) is int and s.seed == value


def test_a_frozen_scenario_refuses_changes_and_rebuilds_a_scenario():
    from ftc_core import FrozenScenario

    s = Scenario(Tf=7.0, estimator="ekf")
    fs = s.frozen()
    assert isinstance(fs, FrozenScenario) and dict(fs) == s.values() and "name" not in fs
    assert fs.Tf == fs["Tf"] == 7.0 and fs.get("missing") is None
    with pytest.raises(AttributeError, match="refuses changes"):
        fs.Tf = 8.0
    with pytest.raises(TypeError):
        fs["Tf"] = 8.0
    with pytest.raises(AttributeError, match="no parameter 'Tff'"):
        fs.Tff
    s.Tf = 8.0                                   # the copy does not follow the scenario
    assert fs.Tf == 7.0 and hash(fs) == hash(Scenario(Tf=7.0, estimator="ekf").frozen())
    import copy
    import pickle
    assert pickle.loads(pickle.dumps(fs)) == fs == copy.deepcopy(fs)
    again = fs.scenario(seed=3)
    assert isinstance(again, Scenario) and again.Tf == 7.0 and again.seed == 3 and again.estimator == "ekf"


def test_values_defaults_and_labels_are_the_scenarios():
    s = Scenario(Tf=7.0, fa1=-0.1, replan=True)
    assert list(s.values().items()) == [(k, v) for k, v in s.param.values().items() if k != "name"]
    assert list(Scenario.defaults().items()) == [(k, p.default) for k, p in Scenario.param.objects("existing").items()
                                                 if k != "name"]
    assert Scenario.label_of("Tf") == "Desired transfer time T_f [s]" and Scenario.label_of("name") == "Name"


# --- a FrozenScenario holds checked values only ---------------------------------------------------------

@pytest.mark.parametrize("changes", [dict(eps1=1.5), dict(T_win=1e-3), dict(Tf=19.5), dict(Tf_max=5.0),
                                     dict(Ts=1e-5, T_end=100.0)])
def test_a_frozen_scenario_of_values_that_break_a_rule_raises_what_validate_raises(changes):
    from ftc_core import FrozenScenario

    s = Scenario()
    s.param.update(**changes)                   # combinations are not checked on assignment
    with pytest.raises(ParameterError) as expected:
        s.validate()
    for build in (lambda: FrozenScenario(s.values()), s.frozen, lambda: Scenario().frozen().copy(**changes)):
        with pytest.raises(ParameterError) as got:
            build()
        assert str(got.value) == str(expected.value) and got.value.names == expected.value.names


@pytest.mark.parametrize("name, value", [("Ts", 0.5), ("S1", 0.0), ("seed", 1.5), ("noise", "0.01"),
                                         ("estimator", "kalman"), ("replan", 1), ("Tff", 1.0)])
def test_a_frozen_scenario_of_a_bad_value_raises_what_assignment_raises(name, value):
    from ftc_core import FrozenScenario

    with pytest.raises((ValueError, TypeError)) as got:
        FrozenScenario({**Scenario.defaults(), name: value})
    if name in Scenario.param:
        with pytest.raises((ValueError, TypeError)) as expected:
            setattr(Scenario(), name, value)
        assert type(got.value) is type(expected.value) and str(got.value) == str(expected.value)
    else:
        assert isinstance(got.value, ParameterError) and got.value.names == (name,)


def test_a_frozen_scenario_checks_the_rules_it_is_given_as_frozen_does():
    # an application's rules extend the library's (app.compute.PAGE_RULES adds a work budget)
    from ftc_core import FrozenScenario
    from ftc_core.rules import ratio_rule

    budget = Scenario.rules + (ratio_rule("T_end", "Ts", 10_000, slack=1e-9, message=lambda v: "over the budget"),)
    values = {**Scenario.defaults(), "T_end": 30.0}                 # 30 000 samples at the default Ts
    FrozenScenario(values)                                          # the library's rules allow it
    with pytest.raises(ParameterError) as expected:
        Scenario(**values).frozen(budget)
    with pytest.raises(ParameterError) as got:
        FrozenScenario(values, budget)
    assert str(got.value) == str(expected.value) and got.value.names == ("T_end", "Ts")
    with pytest.raises(ParameterError, match="T_f,max"):           # the library's rules come first
        FrozenScenario({**values, "Tf_max": 5.0}, budget)


def test_a_frozen_scenario_stores_values_as_a_scenario_does():
    import pickle

    from ftc_core import FrozenScenario

    fs = FrozenScenario({"Tf": 7, "seed": np.uint32(3), "fa1": np.float64(0.25)})    # a record may be partial
    assert (type(fs.Tf), type(fs.seed), type(fs.fa1)) == (float, int, float)
    assert set(fs.lacking()) == set(Scenario.defaults()) - {"Tf", "seed", "fa1"}
    record = simulate_named_family()
    assert pickle.loads(pickle.dumps(record)) == record        # an unregistered family's name survives a pickle


def simulate_named_family():
    from ftc_core import QUINTIC, ReferenceFamily, simulate

    sim = simulate(Scenario(T_end=2.0, t_start=0.0, Tf=1.0), family=ReferenceFamily("mine", QUINTIC.shape))
    assert sim.scenario.family == "mine"
    return sim.scenario


def test_canary_param_privates_the_scenario_uses():
    # issue 34: FrozenScenario (and Registered.checked) checks a Selector's or a Boolean's value with param's private
    # Parameter._validate (no public way checks a value without setting it on an instance, which costs a
    # Scenario's construction, about a millisecond): pinned in pyproject.toml (param>=2.1,<2.6, as tested on
    # 2.5); this fails first if an upgrade renames it or stops it raising. Bounded overrides no private:
    # it checks in __set__ (the descriptor protocol) before param does.
    import tomllib
    from pathlib import Path

    pins = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"]["dependencies"]
    (pin,) = [d for d in pins if d.startswith("param")]
    assert pin == "param>=2.1,<2.6" and (2, 1) <= tuple(map(int, param.__version__.split(".")[:2])) < (2, 6)
    for name, good, bad, base in (("estimator", "kernel", "kalman", param.Selector),
                                  ("family", "bezier", "spline", param.Selector), ("replan", True, 1, param.Boolean)):
        p = Scenario.param[name]
        assert isinstance(p, base) and type(p)._validate is base._validate        # param's own, not overridden
        p._validate(good)
        with pytest.raises(ValueError, match=name):
            p._validate(bad)
    from ftc_core.scenario import Bounded

    assert not {"_validate_value", "_validate_bounds", "_validate"} & set(vars(Bounded))   # param's own stay
