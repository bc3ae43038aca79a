"""Observed outcome of a run: tracked, saturated or failed."""
from dataclasses import replace
from math import exp, log, sqrt
from types import MappingProxyType

import numpy as np
import pytest
from scipy.optimize import brentq

from ftc_core import (FAILED, SATURATED, TRACKED, VERDICTS, Scenario, Simulation, bezier_reference,
                      outcome, simulate)
from ftc_core.outcome import settling_time

# default gains: e1' = -2 e1 settles by ln(50)/2 = 1.96 s; s^2 + 3 s + 2.25 = (s + 1.5)^2, so from a unit
# offset e2 = (1 + 1.5 t) exp(-1.5 t), which is the slower one
T_S = brentq(lambda t: (1 + 1.5 * t) * exp(-1.5 * t) - 0.02, 1.0, 10.0)
TARGET = (2.0, 2.5)


def test_verdicts():
    assert VERDICTS == (TRACKED, SATURATED, FAILED) == ("tracked", "saturated", "failed")


# --- settling time of the error dynamics of (13)-(14) ---

def test_settling_time_of_the_default_gains_is_the_double_pole():
    assert T_S == pytest.approx(3.889, abs=1e-3)
    assert settling_time(2.0, 3.0, 2.25) == pytest.approx(T_S, abs=1e-9)


def test_settling_time_of_a_slow_first_output():
    # exp(-0.5 t) = 0.02 at ln(50) / 0.5 = 7.82 s > T_S
    assert settling_time(0.5, 3.0, 2.25) == pytest.approx(log(50) / 0.5, rel=1e-12)


def test_settling_time_overdamped():
    # poles -1, -4: e2 = (4 exp(-t) - exp(-4 t)) / 3
    T = brentq(lambda t: (4 * exp(-t) - exp(-4 * t)) / 3 - 0.02, 1.0, 10.0)
    assert settling_time(10.0, 5.0, 4.0) == pytest.approx(T, abs=1e-9)


def test_settling_time_underdamped_uses_the_envelope():
    # poles -1 +- 2i: envelope (sqrt(5) / 2) exp(-t) = 0.02
    assert settling_time(10.0, 2.0, 5.0) == pytest.approx(log(sqrt(5) / 2 / 0.02), rel=1e-12)


@pytest.mark.parametrize("gains", [(0.0, 3.0, 2.25), (2.0, 0.0, 2.25), (2.0, 3.0, 0.0)])
def test_no_settling_without_asymptotic_stability(gains):
    assert settling_time(*gains) == np.inf


# --- hand-built records: t = 0, 0.5, ..., 10, reference (1, 2) -> (2, 2.5) over [0, Tf] ---

def record(F_offset=None, u_free=None, Tf=2.0, status="ok", **params):
    """A Simulation of 21 samples that follows the Bezier reference plus ``F_offset`` (21, 2)."""
    Ts, n = 0.5, 21
    t = np.arange(n) * Ts
    ref = bezier_reference(0.0, Tf, (1.0, 2.0), TARGET)
    reference = ref(t)[:, [0, 3]]
    F = reference + (np.zeros((n, 2)) if F_offset is None else F_offset)
    x = np.column_stack([F[:, 0], np.zeros(n), F[:, 1]])
    u_free = np.zeros((n, 2)) if u_free is None else u_free
    S = np.array([1.0, 0.6])
    p = dict(S1=S[0], S2=S[1], K1=2.0, K2=3.0, K3=2.25, Ts=Ts, T_win=1.0, noise=0.01,
             fa1=0.0, ta1=0.0, fa2=0.0, ta2=0.0, loss1=0.0, loss2=0.0) | params
    z = np.zeros((n, 2))
    return Simulation(t=t, x=x, y=x, u=np.clip(u_free, -S, S), u_free=u_free, u_nominal=z, fault=z,
                      fault_estimate=z, derivative_estimate=z, reference=reference, ref=ref, status=status,
                      diverged_at=None if status == "ok" else 10.5,
                      scenario=MappingProxyType(p))    # Ts = 0.5 s: beyond a FrozenScenario's bounds


def offsets(*entries):
    """(21, 2) output offsets from ``(sample, output, value)``."""
    e = np.zeros((21, 2))
    for k, j, v in entries:
        e[k, j] = v
    return e


def free_inputs():
    """u1' outside +-1 at samples 3, 4; u2' outside +-0.6 at 4, 5, 6; on the limit (not outside) at 7, 8."""
    u = np.zeros((21, 2))
    u[3, 0], u[4, 0], u[8, 0] = 1.2, -1.01, -1.0
    u[4, 1], u[5, 1], u[6, 1], u[7, 1] = 0.61, -0.7, 0.9, 0.6
    return u


# settled from 2 + T_S = 5.89 s: samples 12 (t = 6) to 20; the error 0.5 at t = 5.5 is before
ERRORS = offsets((11, 0, 0.5), (14, 0, 0.013), (18, 1, -0.008))


def test_share_and_final_error_of_a_hand_built_record():
    o = outcome(record(ERRORS, free_inputs()))
    assert o.saturated_share == 4 / 21                      # samples 3, 4, 5, 6
    assert o.saturated_share_per_input == (2 / 21, 3 / 21)
    assert o.final_error == pytest.approx(0.013, rel=1e-9)
    assert o.arrival == 2.0 and o.target == pytest.approx(TARGET, abs=1e-12)
    assert o.settled_from == pytest.approx(2.0 + T_S, abs=1e-9)
    assert o.tolerance == 0.02                               # 2 x noise 0.01
    # 4 samples x 0.5 s = 2 s outside >= T_win = 1 s, target reached: saturated
    assert o.verdict == SATURATED
    assert "u1' and u2' left ±S on 19 %" in o.reason


def test_a_missed_target_fails_before_saturation_counts():
    o = outcome(record(ERRORS + offsets((20, 1, 0.021)), free_inputs()))
    assert o.final_error == pytest.approx(0.021, rel=1e-9)
    assert o.verdict == FAILED and o.reason.startswith("missed the target (2, 2.5)")


@pytest.mark.parametrize("T_win, verdict", [(2.0, SATURATED), (2.01, TRACKED)])
def test_saturation_counts_from_one_estimator_window_in_total(T_win, verdict):
    # 4 samples x 0.5 s = 2 s outside the limits
    assert outcome(record(ERRORS, free_inputs(), T_win=T_win)).verdict == verdict


def test_inside_the_limits_and_on_target_is_tracked():
    o = outcome(record(ERRORS))
    assert o.verdict == TRACKED and o.saturated_share == 0.0
    assert o.reason.endswith("the free inputs stayed within ±S")


def test_no_noise_keeps_a_tolerance_floor():
    assert outcome(record(noise=0.0)).tolerance == 0.01


def test_a_fault_step_restarts_the_settling():
    # fault on actuator 2 at 3 s, estimated by 3 + T_win = 4 s: settled from 4 + T_S = 7.89 s (samples 16 on),
    # so the 0.013 at t = 7 no longer counts
    o = outcome(record(ERRORS, fa2=0.1, ta2=3.0))
    assert o.settled_from == pytest.approx(4.0 + T_S, abs=1e-9)
    assert o.final_error == pytest.approx(0.008, rel=1e-9)
    assert outcome(record(ERRORS, loss1=0.2, ta1=3.0)).settled_from == pytest.approx(4.0 + T_S, abs=1e-9)
    # a fault after the record, or of zero amplitude, does not
    assert outcome(record(ERRORS, fa2=0.1, ta2=50.0)).settled_from == pytest.approx(2.0 + T_S, abs=1e-9)
    assert outcome(record(ERRORS, ta2=3.0)).settled_from == pytest.approx(2.0 + T_S, abs=1e-9)


@pytest.mark.parametrize("end_offset, verdict", [(0.019, TRACKED), (0.021, FAILED)])
def test_a_reference_arriving_after_the_record_is_judged_on_the_last_window(end_offset, verdict):
    # arrival 12 s > t_end = 10 s: no final error; the last T_win = 1 s (t = 9, 9.5, 10) against the reference
    o = outcome(record(offsets((17, 0, 0.5), (19, 1, end_offset)), Tf=12.0))
    assert o.final_error is None and o.arrival == 12.0
    assert o.settled_from == pytest.approx(12.0 + T_S, abs=1e-9)
    assert o.verdict == verdict
    assert "not judged" in o.reason and f"{end_offset:.3g} off the followed reference" in o.reason


def test_a_diverged_record_fails_without_final_error():
    sim = replace(record(ERRORS, status="diverged"), reason="F1 reached 0: the parametrization (3) is singular")
    o = outcome(sim)
    assert o.verdict == FAILED and o.final_error is None
    assert o.reason.startswith("diverged at 10.5 s: F1 reached 0")


def test_an_empty_record():
    sim = record(status="diverged")
    sim = replace(sim, **{name: getattr(sim, name)[:0] for name in ("t", "x", "u_free", "reference")})
    o = outcome(sim)
    assert o.verdict == FAILED and o.saturated_share == 0.0 and o.saturated_share_per_input == (0.0, 0.0)
    sim = replace(sim, status="ok")
    with pytest.raises(ValueError, match="no samples"):
        outcome(sim)


def test_bad_records_raise():
    sim = record()
    sim.x[3, 2] = np.nan
    with pytest.raises(ValueError, match="sim.x holds non-finite values"):
        outcome(sim)
    sim = record()
    sim = replace(sim, scenario=MappingProxyType({k: v for k, v in sim.params.items() if k not in ("K3", "noise")}))
    with pytest.raises(ValueError, match="lacks K3, noise"):
        outcome(sim)


# --- real runs ---

def run(**changes):
    sim = simulate(Scenario(**changes))
    return sim, outcome(sim)


def test_default_run_is_tracked():
    sim, o = run()
    assert o.verdict == TRACKED
    assert o.settled_from == pytest.approx(10.0 + 0.1 + T_S, abs=1e-9)   # after the fault on actuator 2
    assert 0 < o.final_error < 0.0065                                  # noise ±0.01


def test_without_compensation_the_target_is_missed():
    _, o = run(ftc=False)
    assert o.verdict == FAILED
    assert o.final_error == pytest.approx(0.30, abs=0.01)


def test_a_plan_too_fast_for_u2_is_saturated_but_reaches_the_target():
    _, o = run(Tf=3.0)
    assert o.verdict == SATURATED
    assert o.saturated_share_per_input[0] == 0.0
    assert o.saturated_share == o.saturated_share_per_input[1] == pytest.approx(0.0437, abs=0.002)
    assert o.final_error < 0.0065


def test_a_severe_fault_saturates_less_after_replanning():
    # predicted severe; observed: the target is still reached, with u2' outside its limit much of the time
    _, plain = run(fa2=0.3, ta2=3.0, fa1=0.0)
    sim, replanned = run(fa2=0.3, ta2=3.0, fa1=0.0, replan=True)
    assert sim.classification.fault_class == "severe"
    assert plain.verdict == replanned.verdict == SATURATED
    assert plain.saturated_share == pytest.approx(0.354, abs=0.01)
    assert replanned.saturated_share == pytest.approx(0.146, abs=0.01)
    assert plain.target == pytest.approx(TARGET, abs=1e-12)
    assert replanned.target == pytest.approx(tuple(sim.classification.new_target), abs=1e-12)
    assert replanned.final_error < replanned.tolerance and plain.final_error < plain.tolerance


def test_a_dynamically_severe_fault_is_tracked_after_postponing():
    # Figs. 6-7: without replanning u1' sits on its limit; the postponed reference keeps it inside
    _, plain = run(F1_target=3.5, fa1=-0.7, ta1=1.0, fa2=0.0)
    sim, replanned = run(F1_target=3.5, fa1=-0.7, ta1=1.0, fa2=0.0, replan=True)
    assert plain.verdict == SATURATED and plain.saturated_share_per_input[0] > 0.25
    assert replanned.verdict == TRACKED
    assert replanned.arrival == sim.ref.arrival > plain.arrival == 7.0
    assert replanned.settled_from == pytest.approx(replanned.arrival + T_S, abs=1e-9)


def test_a_postponed_arrival_after_the_record_is_not_judged_on_the_target():
    sim, o = run(F1_target=3.5, fa1=-0.7, ta1=1.0, fa2=0.0, replan=True, T_end=12.0)
    assert o.arrival > 12.0 and o.final_error is None
    assert o.verdict == TRACKED and "not judged" in o.reason


def test_a_late_fault_is_judged_after_its_transient():
    # F_a1 = 0.5 at 12 s, after arrival + T_S = 10.9 s: a transient of ~0.045 is accommodated
    sim, o = run(fa1=0.5, ta1=12.0)
    assert o.settled_from == pytest.approx(12.1 + T_S, abs=1e-9)
    assert o.verdict == TRACKED
    transient = (sim.t >= 7.0 + T_S) & (sim.t < o.settled_from)
    assert np.max(np.abs(sim.outputs[transient] - TARGET)) > 2 * o.tolerance


def test_a_diverged_run_fails():
    sim, o = run(F1_target=0.2, fa1=-0.9, ta1=0.5, fa2=0.0)
    assert sim.status == "diverged"
    assert o.verdict == FAILED and o.final_error is None
    assert o.reason.startswith(f"diverged at {sim.diverged_at:.3g} s: F1 reached 0")


def test_no_run_is_named():
    with pytest.raises(TypeError, match="sim must be a Simulation, got NoneType"):
        outcome(None)
