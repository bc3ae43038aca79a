"""Scenario: defaults of the paper, single-parameter bounds and combined checks."""
import pytest

from ftc_core import Scenario


def test_defaults_are_the_papers_example():
    # Section 4-5: F(0) = (1, 2), Tf,des = 6 s, Tf,max = 15 s, T_win = 0.1, S = (1, 0.6), noise +-0.01
    s = Scenario()
    assert (s.F1_start, s.F2_start, s.Tf, s.Tf_max, s.T_win) == (1.0, 2.0, 6.0, 15.0, 0.1)
    assert (s.S1, s.S2, s.noise) == (1.0, 0.6, 0.01)
    assert (s.ftc, s.estimator) == (True, "kernel")
    s.validate()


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


@pytest.mark.parametrize("kwargs, match", [
    (dict(eps1=1.0), r"eps1"), (dict(eps2=0.7), r"eps2"), (dict(T_win=0.001), r"T_win"),
    (dict(t_start=15.0), r"t_start \+ Tf"), (dict(Tf=16.0, T_end=30.0), r"Tf must be <= Tf_max"),
    (dict(T_end=1000.0, Ts=1e-5), r"T_end/Ts")])
def test_validate_checks_combinations(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Scenario(**kwargs).validate()


@pytest.mark.parametrize("name, value, message", [
    ("Tf", 0.0, r"Tf must be in \(0, 100\], got 0"),
    ("F1_target", -1.0, r"F1_target must be in \(0, 10\], got -1"),
    ("loss2", 1.0, r"loss2 must be in \[0, 1\), got 1"),
])
def test_out_of_range_message_states_the_whole_range(name, value, message):
    with pytest.raises(ValueError, match=message):
        Scenario(**{name: value})
