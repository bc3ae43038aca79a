"""Accepting, refusing and rolling back a session's values (:class:`app.admission.Admission`)."""
from __future__ import annotations

import pytest

from app.admission import Admission
from app.state import DashboardState
from ftc_core import Scenario

TF = Scenario.label_of("Tf")


@pytest.fixture
def gate():
    return Admission(Scenario())


def test_probe_refuses_without_touching_the_scenario(gate):
    before = gate.scenario.values()
    gate.probe({"Tf": 12.0, "Tf_max": 20.0})                     # accepted: no exception
    with pytest.raises(ValueError, match="page's budget"):
        gate.probe({"T_end": 200.0, "Ts": 1e-4})                  # the page's budget, not only the library's rules
    with pytest.raises(ValueError, match="Tf must be <= Tf_max"):
        gate.probe({"Tf": 16.0})
    with pytest.raises(TypeError):
        gate.probe({"seed": 1.5})
    assert gate.scenario.values() == before


def test_refusal_names_the_label_and_the_range_given_the_other_values(gate):
    exc = ValueError("why")
    assert gate.refusal({"Tf": 16.0}, exc) == f"{TF} = 16 is not allowed: it must be in [0.1, 15] now (why)"
    # with a larger Tf_max, t_start + Tf <= T_end bounds Tf instead: 1 + Tf <= 20
    now = {**gate.scenario.values(), "Tf_max": 30.0}
    assert gate.refusal({"Tf": 25.0}, exc, now=now) == f"{TF} = 25 is not allowed: it must be in [0.1, 19] now (why)"
    gate.scenario.T_end = 12.0                                    # the scenario's values are the default context
    assert "it must be in [0.1, 11] now" in gate.refusal({"Tf": 25.0, "replan": True}, exc)


def test_refusal_of_a_whole_number_and_of_several_values(gate):
    text = gate.refusal({"seed": 1.5}, TypeError("not an int"))
    assert text == f"{Scenario.label_of('seed')} = 1.5 is not allowed: it must be a whole number in [0, 4294967295]"
    assert gate.refusal({"Tf": 16.0, "T_end": 3.0}, ValueError("both")) == "both"   # no single range to give


def test_fitting_keeps_values_that_fit_together(gate):
    # Tf = 18 alone breaks Tf <= Tf_max = 15; with Tf_max = 20 it fits: both are kept
    assert gate.fitting({"Tf": 18.0, "Tf_max": 20.0}) == ({"Tf": 18.0, "Tf_max": 20.0}, {})
    # t_start = 5 then leaves Tf <= 15 only: Tf is refused with its reason, the others are kept
    kept, refused = gate.fitting({"Tf": 18.0, "Tf_max": 20.0, "t_start": 5.0})
    assert kept == {"Tf_max": 20.0, "t_start": 5.0}
    assert list(refused) == ["Tf"] and refused["Tf"][0] == 18.0
    assert "t_start + Tf must be <= T_end" in str(refused["Tf"][1])


def test_apply_fitting_applies_once_and_names_each_refused_value(gate):
    calls = []

    def apply(**values):
        calls.append(values)
        gate.scenario.param.update(**values)

    bad = gate.apply_fitting({"Ts": 1.0, "Tf": 18.0, "Tf_max": 20.0, "t_start": 5.0}, apply)
    assert calls == [{"Tf_max": 20.0, "t_start": 5.0}]
    ts, tf = bad
    # out of its own bounds [1e-05, 0.05]; the page's budget T_end / Ts <= 200000 raises the lower end
    assert ts.startswith(f"{Scenario.label_of('Ts')} = 1 is not allowed: it must be in [0.0001, 0.05] now")
    # named with the range it allows after the others were applied: t_start + Tf <= T_end = 20
    assert tf.startswith(f"{TF} = 18 is not allowed: it must be in [0.1, 15] now")
    malformed, = gate.apply_fitting({"Ts": "fast"}, apply)
    assert "Ts (Sampling period Ts [s])" in malformed and "'fast'" in malformed
    assert len(calls) == 1                                        # nothing fits: no call


def test_roll_back_restores_and_reports_what_changed(gate):
    gate.scenario.param.update(fa1=0.5, Tf=8.0, replan=True)
    changed = gate.roll_back(gate.accepted)
    assert gate.scenario.values() == Scenario().values()
    assert sorted(changed) == [("Tf", 6.0), ("fa1", 0.3)]         # replan is restored, not reported
    assert gate.roll_back(gate.accepted) == []


def test_refuse_words_and_roll_back(gate):
    gate.scenario.param.update(fa1=0.5, seed=3)
    message, changed = gate.refuse("Not allowed.", back_to=gate.accepted)
    assert message == (f"Not allowed. Back to {Scenario.label_of('fa1')} = 0.3, "
                       f"{Scenario.label_of('seed')} = 0.")
    assert changed == [("fa1", 0.3), ("seed", 0)] and gate.scenario.fa1 == 0.3
    assert gate.refuse("Nothing to undo") == ("Nothing to undo.", [])


def test_accept_moves_the_roll_back_point(gate):
    gate.scenario.fa1 = 0.5
    gate.accept()
    gate.scenario.fa1 = 0.7
    assert gate.roll_back(gate.accepted) == [("fa1", 0.5)]


def test_set_quietly_marks_its_changes_even_when_refused(gate):
    seen = []
    gate.scenario.param.watch(lambda e: seen.append((e.name, gate.adjusting)), ["fa1"])
    gate.set_quietly({"fa1": 0.4})
    gate.scenario.fa1 = 0.2
    assert seen == [("fa1", True), ("fa1", False)]
    with pytest.raises(ValueError):
        gate.set_quietly({"fa1": 99.0})
    assert not gate.adjusting


def test_on_slider_rounds_to_the_step_and_clips_to_the_sliders_range(gate):
    assert gate.on_slider("F1_target", 1.2345) == 1.25            # step 0.05
    assert gate.on_slider("F1_target", 50.0) == 4.0               # the slider's soft bounds [0.2, 4]
    assert gate.on_slider("F1_target", -3.0) == 0.2


@pytest.mark.parametrize("how", ["slider", "update"])
def test_the_page_never_stays_on_a_refused_value(how):
    state = DashboardState()
    shown, rejected = state.result, []
    state.param.watch(lambda e: rejected.append(state.scenario.Tf), ["rejected"])
    if how == "slider":
        state.scenario.Tf = 16.0                                  # a slider sets the scenario directly
    else:
        assert state.update(Tf=16.0) is False
    assert state.scenario.Tf == 6.0 and rejected == [6.0]         # restored before the widgets are told
    assert state.message.startswith(f"{TF} = 16 is not allowed: it must be in [0.1, 15] now")
    assert state.message.endswith(f"Back to {TF} = 6.") == (how == "slider")
    assert state.result is shown
