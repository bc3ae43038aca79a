"""The rules table (ftc_core.rules): ranges, their intersection, the rules' checks, messages and dependencies."""
import math

import pytest

from ftc_core import Scenario
from ftc_core.rules import (MAX_SAMPLES, RULES, Range, Rule, allowed_range, broken_rule, range_dependencies,
                            ratio_rule)


def _rule(names, ranges=None, holds=lambda v: True):
    """A rule over ``names`` with the given ``ranges`` and check, its message naming them."""
    return Rule(names=names, holds=holds, message=lambda v: f"{names} broken", ranges=ranges or {})


def test_a_range_is_unbounded_by_default_and_intersects_end_by_end():
    assert Range() == (-math.inf, math.inf, True, True)
    a, b = Range(0.0, 2.0, False, True), Range(1.0, 3.0, True, False)        # (0, 2] & [1, 3) = [1, 2]
    assert a & b == b & a == Range(1.0, 2.0, True, True)
    assert a & Range() == a
    closed, open_ = Range(0.0, 1.0, True, True), Range(0.0, 1.0, False, False)   # at equal ends the open one wins
    assert closed & open_ == open_ & closed == open_
    assert Range(hi=5.0) & Range(lo=7.0) == Range(7.0, 5.0, True, True)         # empty: lo > hi, left to the caller


@pytest.mark.parametrize("changes, message", [
    (dict(eps1=1.0), "eps1 must be in [0, S1) = [0, 1), got eps1 = 1"),
    (dict(eps2=0.75), "eps2 must be in [0, S2) = [0, 0.6), got eps2 = 0.75"),
    (dict(T_win=0.001), "T_win must be >= 2*Ts = 0.002 s, got T_win = 0.001 s"),
    (dict(t_start=15.0), "t_start + Tf must be <= T_end = 20 s, got t_start + Tf = 21 s"),
    (dict(Tf=16.0, T_end=30.0), "Tf must be <= Tf_max = 15 s, got Tf = 16 s"),
    (dict(T_end=1000.0, Ts=1e-4), "T_end/Ts must be <= 2000000 samples, got 10000000 with T_end = 1000 s, "
                                  "Ts = 0.0001 s")])
def test_broken_rule_is_the_one_the_values_break_with_its_message(changes, message):
    v = {**Scenario.defaults(), **changes}
    rule = broken_rule(v)
    assert rule in RULES and rule.message(v) == message
    assert broken_rule(Scenario.defaults()) is None


@pytest.mark.parametrize("changes, holds", [
    (dict(eps1=0.999), True), (dict(eps1=1.0), False),                          # eps1 < S1, strictly
    (dict(T_win=2e-3), True), (dict(T_win=2e-3 * (1 - 1e-10)), True),           # T_win >= 2 Ts, to rounding
    (dict(T_win=2e-3 * (1 - 1e-8)), False),
    (dict(t_start=14.0), True), (dict(t_start=14.0 + 1e-9), False),             # t_start + Tf <= T_end
    (dict(Tf=15.0, T_end=30.0), True), (dict(Tf=15.0 + 1e-9, T_end=30.0), False),  # Tf <= Tf_max
    (dict(T_end=200.0, Ts=1e-4), True), (dict(T_end=200.001, Ts=1e-4), False)])    # T_end/Ts <= MAX_SAMPLES
def test_each_rule_holds_up_to_its_boundary(changes, holds):
    assert (broken_rule({**Scenario.defaults(), **changes}) is None) == holds
    assert MAX_SAMPLES == 2_000_000


def test_broken_rule_checks_in_the_order_of_the_table():
    first = _rule(("a",), holds=lambda v: v["a"] > 0)
    second = _rule(("b",), holds=lambda v: v["b"] > 0)
    assert broken_rule({"a": -1, "b": -1}, (first, second)) is first
    assert broken_rule({"a": -1, "b": -1}, (second, first)) is second
    assert broken_rule({"a": 1, "b": -1}, (first, second)) is second
    assert broken_rule({"a": 1, "b": 1}, (first, second)) is None and broken_rule({}, ()) is None


def test_ratio_rule_bounds_numerator_and_denominator_with_its_slack():
    # a / b <= 10 with a relative slack of 1 %: a <= 10.1 b passes; the ranges leave a <= 10 b and b >= a / 10
    rule = ratio_rule("a", "b", 10.0, lambda v: f"a/b = {v['a'] / v['b']:g}", slack=0.01)
    assert rule.names == ("a", "b")
    assert rule.holds({"a": 101.0, "b": 10.0}) and not rule.holds({"a": 102.0, "b": 10.0})
    assert not ratio_rule("a", "b", 10.0, rule.message).holds({"a": 101.0, "b": 10.0})   # no slack by default
    assert rule.message({"a": 102.0, "b": 10.0}) == "a/b = 10.2"
    assert rule.ranges["a"]({"a": 1.0, "b": 4.0}) == Range(hi=40.0)
    assert rule.ranges["b"]({"a": 50.0, "b": 4.0}) == Range(lo=5.0)


def test_allowed_range_intersects_the_ranges_of_every_rule_naming_the_parameter():
    rules = (_rule(("a", "b"), {"a": lambda v: Range(hi=v["b"])}),
             _rule(("a", "c"), {"a": lambda v: Range(lo=v["c"], hi=3.0, hi_inclusive=False)}),
             _rule(("b",), {"b": lambda v: Range(lo=0.0, lo_inclusive=False)}))
    v = {"a": 2.0, "b": 5.0, "c": 1.0}
    assert allowed_range("a", v, rules) == (1.0, 3.0, True, False)          # [.., 5] & [1, 3)
    assert allowed_range("a", {**v, "b": 2.5}, rules) == (1.0, 2.5, True, True)
    assert allowed_range("b", v, rules) == (0.0, math.inf, False, True)
    assert allowed_range("c", v, rules) == Range()                        # named by a rule, bounded by none


def test_range_dependencies_are_the_other_names_of_the_rules_bounding_it():
    rules = (_rule(("a", "b"), {"a": lambda v: Range()}),
             _rule(("c", "d", "e"), {"c": lambda v: Range(), "d": lambda v: Range()}))
    assert range_dependencies("a", rules) == ("b",)
    assert range_dependencies("b", rules) == ()                            # b's range is not the table's
    assert range_dependencies("c", rules) == ("d", "e")
    assert range_dependencies(None, rules) == ("b", "c", "d", "e")         # a bounds no other parameter's range


def test_the_rules_bound_each_parameter_by_the_others():
    v = {**Scenario.defaults(), "T_end": 20.0, "t_start": 1.0, "Tf": 6.0, "Tf_max": 15.0, "Ts": 1e-3, "T_win": 0.1,
         "S1": 1.0, "eps1": 0.05}
    assert Scenario.allowed_range("Tf", v) == (-math.inf, 15.0, True, True)        # Tf <= min(T_end - t_start, Tf_max)
    assert Scenario.allowed_range("Tf", {**v, "T_end": 10.0}) == (-math.inf, 9.0, True, True)
    assert Scenario.allowed_range("T_end", v) == (7.0, 2000.0, True, True)  # t_start + Tf <= T_end <= MAX_SAMPLES Ts
    assert Scenario.allowed_range("T_win", v) == (2e-3, math.inf, True, True)       # T_win >= 2 Ts
    assert Scenario.allowed_range("Ts", v) == (1e-5, 0.05, True, True)              # T_end / MAX_SAMPLES <= Ts <= T_win / 2
    assert Scenario.allowed_range("eps1", v) == (-math.inf, 1.0, True, False)       # eps1 < S1
    assert Scenario.allowed_range("S1", v) == (0.05, math.inf, False, True)
    assert set(Scenario.range_dependencies()) == {"T_end", "t_start", "Tf", "Tf_max", "T_win", "Ts", "S1", "S2",
                                                  "eps1", "eps2"}
    assert set(Scenario.range_dependencies("Tf")) == {"t_start", "T_end", "Tf_max"}
    assert Scenario.range_dependencies("K1") == () and Scenario.allowed_range("K1", v) == (-math.inf, math.inf,
                                                                                            True, True)


@pytest.mark.parametrize("changes, names", [
    (dict(eps1=1.0), ("eps1", "S1")), (dict(eps2=0.7), ("eps2", "S2")), (dict(T_win=0.001), ("T_win", "Ts")),
    (dict(t_start=15.0), ("t_start", "Tf", "T_end")), (dict(Tf=16.0, T_end=30.0), ("Tf", "Tf_max")),
    (dict(T_end=1000.0, Ts=1e-4), ("T_end", "Ts"))])
def test_each_rule_refuses_naming_its_parameters_and_bounds_them(changes, names):
    from ftc_core.scenario import ParameterError

    v = {**Scenario.defaults(), **changes}
    with pytest.raises(ParameterError) as err:
        Scenario.check(v)
    assert err.value.names == names
    for name in changes:                               # the range the others leave it holds the default value
        lo, hi, lo_in, hi_in = Scenario.allowed_range(name, v)
        x = Scenario.defaults()[name]
        assert (lo <= x if lo_in else lo < x) and (x <= hi if hi_in else x < hi), name
    for name in names:                                 # and not the value that broke the rule
        lo, hi, lo_in, hi_in = Scenario.allowed_range(name, v)
        assert not ((lo <= v[name] if lo_in else lo < v[name]) and (v[name] <= hi if hi_in else v[name] < hi)), name
