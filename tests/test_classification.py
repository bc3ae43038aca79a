"""Fault classes (paper, Section 5), offline and online."""
import numpy as np
import pytest

from ftc_core import (ACCOMMODABLE, DYNAMICALLY_SEVERE, NO_FAULT, SEVERE, Scenario, classify, min_transfer_time,
                      nominal_limits, simulate)
from ftc_core.classification import class_of
from ftc_core.replanning import min_remaining_time, nearest_reachable

# start (1, 2) -> target (1, 3), no margins: T_min = sqrt(26.4 / (0.6 + 0.1)) = 6.1412 (the jump
# of u2 at tau = 0 binds, see test_regions); a fault F_a2 = +0.1 lifts the upper limit to 0.7:
# T_min = sqrt(26.4 / 0.8) = 5.7446.
HAND = dict(F1_start=1.0, F2_start=2.0, F1_target=1.0, F2_target=3.0, eps1=0.0, eps2=0.0, fa1=0.0, fa2=0.0)


@pytest.mark.parametrize("extra, cls, T_min", [
    (dict(Tf=6.0), DYNAMICALLY_SEVERE, np.sqrt(26.4 / 0.7)),
    (dict(Tf=6.2), ACCOMMODABLE, np.sqrt(26.4 / 0.7)),
    (dict(Tf=6.0, Tf_max=6.1), SEVERE, np.sqrt(26.4 / 0.7)),
    (dict(Tf=6.0, fa2=0.1), ACCOMMODABLE, np.sqrt(26.4 / 0.8)),
    (dict(Tf=6.0, fa2=-0.1), DYNAMICALLY_SEVERE, np.sqrt(26.4 / 0.6)),
])
def test_offline_classes_on_hand_derived_cases(extra, cls, T_min):
    c = classify(Scenario(**{**HAND, **extra}), mode="offline")
    assert c.fault_class == cls
    assert c.T_min == pytest.approx(T_min, rel=1e-9)
    assert c.mode == "offline" and c.t_r is None


def test_offline_dynamically_severe_postpones_with_the_margin():
    s = Scenario(**HAND, Tf=6.0)
    c = classify(s, mode="offline")
    assert c.arrival == pytest.approx(s.t_start + np.sqrt(26.4 / 0.7) * 1.05)
    np.testing.assert_allclose(c.reference.target, [1.0, 3.0])


def test_offline_severe_proposes_the_nearest_reachable_target():
    s = Scenario(**HAND, Tf=6.0, Tf_max=6.1)
    c = classify(s, mode="offline")
    lo, hi = nominal_limits(s)
    assert min_transfer_time((1.0, 2.0), *c.new_target, lo, hi) <= s.Tf_max
    # no reachable grid point is nearer than the proposal (up to the grid spacing)
    F1, F2 = np.meshgrid(np.linspace(0.5, 1.5, 101), np.linspace(2.5, 3.5, 101))
    ok = min_transfer_time((1.0, 2.0), F1, F2, lo, hi) <= s.Tf_max / 1.05
    d = np.hypot(F1 - 1.0, F2 - 3.0)[ok].min()
    assert np.hypot(*(c.new_target - [1.0, 3.0])) <= d + 0.01
    assert c.arrival <= s.t_start + s.Tf_max


def test_class_codes():
    np.testing.assert_array_equal(class_of([1.0, 6.0, 7.0, 15.0, 16.0, np.inf], 6.0, 15.0), [0, 0, 1, 1, 2, 2])


def test_online_default_two_faults_accommodable():
    s = Scenario()
    c = classify(s)
    assert c.mode == "online" and c.detected
    assert [e.fault_class for e in c.events] == [ACCOMMODABLE, ACCOMMODABLE]
    assert c.events[0].t_r == pytest.approx(s.ta1 + 0.2, abs=s.T_win)
    np.testing.assert_allclose(c.Fa_hat, [s.fa1, s.fa2], rtol=0.05)
    assert c.reference is c.events[-1].reference


def test_online_without_fault_is_not_detected():
    c = classify(Scenario(fa1=0.0, fa2=0.0))
    assert c.fault_class == NO_FAULT and not c.detected and c.events == [] and c.plan_feasible


def test_online_uses_the_given_simulation():
    s = Scenario()
    sim = simulate(s)
    assert classify(s, sim=sim).t_r == classify(s).t_r


# A big increase of F1 with F2 at rest: u1* = 0.5 F1' peaks at 0.5 * 3 * (16/9) / 6 = 0.444.
# A fault F_a1 = -0.75 at t = 1 s leaves u1* <= 1 - 0.75 - 0.05 = 0.2: the same path must be
# run at most 0.2 / 0.444 = 0.45 times as fast -- arrival ~14 s < t_start + Tf_max = 16 s.
DYN = dict(F1_target=4.0, F2_target=2.0, fa1=-0.75, ta1=1.0, fa2=0.0)
SEV = dict(DYN, fa1=-0.8)          # u1* <= 0.15: 0.34 times as fast, arrival > 16 s


def test_online_dynamically_severe_hand_case():
    s = Scenario(**DYN)
    c = classify(s)
    assert c.fault_class == DYNAMICALLY_SEVERE
    assert s.t_start + s.Tf < c.arrival <= s.t_start + s.Tf_max
    # the slow-down factor the limits allow, ~0.2 / 0.444, sets the arrival
    kappa = (0.2 - 0.0) / (0.5 * 3 * 16 / 9 / 6)
    assert c.arrival == pytest.approx(c.t_r + (s.t_start + s.Tf - c.t_r) / kappa, rel=0.1)
    np.testing.assert_allclose(c.reference.target, [4.0, 2.0])


def test_online_severe_hand_case_proposes_a_reachable_target():
    s = Scenario(**SEV)
    c = classify(s)
    assert c.fault_class == SEVERE
    assert c.new_target is not None
    assert np.hypot(*(c.new_target - [4.0, 2.0])) < 1.0
    assert c.arrival <= s.t_start + s.Tf_max + 1e-9
    np.testing.assert_allclose(c.reference.target, c.new_target)


def test_online_severe_without_a_remedy_says_why():
    # at rest at the target, a fault F_a2 = +0.4 needs u2* >= -0.15 but B = -0.25 there:
    # any C2 continuation starts with u2* = B, so no target avoids the saturation
    c = classify(Scenario(fa1=0.0, fa2=0.4, ta2=10.0))
    assert c.fault_class == SEVERE and c.new_target is None
    assert "u2*" in c.note and "outside" in c.note


def test_min_remaining_time_from_rest_is_zero_at_an_admissible_target():
    st = [[2.0, 0.0, 0.0], [2.5, 0.0, 0.0]]
    assert min_remaining_time(st, 2.0, 2.5, (-1, -0.6), (1, 0.6), 10.0) == 0.0
    assert np.isinf(min_remaining_time(st, 2.0, 2.5, (-1, -0.1), (1, 0.6), 10.0))   # B = -0.25


def test_nearest_reachable_on_a_disc():
    # reachable: the disc of radius 1 around (3, 0); from (0, 0) the nearest point is (2, 0)
    p = nearest_reachable((0.5, 0.0), lambda F1, F2: np.hypot(F1 - 3.0, F2) <= 1.0, radius=4.0)
    np.testing.assert_allclose(p, [2.0, 0.0], atol=1e-4)


def test_bad_mode():
    with pytest.raises(ValueError, match="mode"):
        classify(Scenario(), mode="sometimes")


# --- the class of a run (issue 7): all events count, the plan's own feasibility is said apart -------

def test_the_worst_event_decides_not_the_last():
    # a severe fault on u2 at 3 s, then a small fault on u1 at 12 s (after the arrival, accommodable)
    c = classify(Scenario(fa2=0.3, ta2=3.0, fa1=0.1, ta1=12.0))
    assert [e.fault_class for e in c.events] == [SEVERE, ACCOMMODABLE]
    assert c.fault_class == SEVERE and c.decisive is c.events[0]
    assert c.t_r == pytest.approx(3.23, abs=0.02) and c.t_d == c.events[0].t_d
    assert c.new_target is not None                     # the severe event's proposal is kept
    assert c.Fa_hat == pytest.approx([0.1, 0.3], abs=0.02)   # all faults known at the last event


def test_the_earliest_of_the_worst_events_is_decisive():
    c = classify(Scenario(fa2=0.3, ta2=3.0, fa1=-1.0, ta1=12.0))
    assert [e.fault_class for e in c.events] == [SEVERE, SEVERE]
    assert c.decisive is c.events[0] and c.t_r == pytest.approx(3.23, abs=0.02)


def test_a_plan_that_saturates_without_fault_is_infeasible():
    # (1, 2) -> (2, 2.5): u2* jumps to 2.2*12*0.5/Tf^2 - 0.05*1*2 at the start; <= S2 - eps2 = 0.55 needs
    # Tf >= sqrt(13.2/0.65) = 4.5064 (the binding constraint); Tf = 3 gives 1.37, far above
    c = classify(Scenario(Tf=3.0))
    assert not c.plan_feasible and c.T_min_fault_free == pytest.approx(np.sqrt(13.2 / 0.65), rel=1e-4)
    free = classify(Scenario(Tf=3.0, fa1=0.0, fa2=0.0))
    assert free.fault_class == NO_FAULT and not free.plan_feasible        # not "dynamically severe"
    assert classify(Scenario()).plan_feasible


def test_offline_reports_the_plan_feasibility_too():
    c = classify(Scenario(Tf=3.0), mode="offline")
    assert not c.plan_feasible and c.T_min_fault_free == pytest.approx(4.51, abs=0.01)


@pytest.mark.parametrize("metric", [None, (1.0,), (1.0, 0.0), (1.0, float("nan")), "ab"])
def test_a_bad_metric_is_named(metric):
    with pytest.raises(ValueError, match="metric must be a pair"):
        classify(Scenario(), metric=metric, mode="offline")


def test_wrong_arguments_are_named():
    with pytest.raises(TypeError, match="scenario must be a Scenario"):
        classify(None)
    with pytest.raises(TypeError, match="sim must be a Simulation"):
        classify(Scenario(), sim="run")
