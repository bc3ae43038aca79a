"""What a page computes (app.compute): one page change is checked once, then computed from its FrozenScenario."""
import pytest

import app.compute as compute_module
from app.compute import PAGE_MAX_SAMPLES, check_page, compute, compute_run
from app.state import DashboardState
from ftc_core import FrozenScenario, Scenario


@pytest.fixture
def checks(monkeypatch):
    """The rule checks made so far (calls of :meth:`Scenario.check`, which every check of the page's or the
    library's rules goes through)."""
    calls = []
    real = Scenario.check.__func__

    def counting(cls, values, rules=None):
        calls.append(rules)
        return real(cls, values, rules)

    monkeypatch.setattr(Scenario, "check", classmethod(counting))
    return calls


@pytest.mark.parametrize("change", [dict(fa1=-0.7, ta1=1.5), dict(replan=True, fa1=-0.7, ta1=1.5),
                                    dict(estimator="ekf")])
def test_one_page_change_is_checked_once(checks, change):
    state = DashboardState()                                        # in the foreground
    checks.clear()
    assert state.update(**change) and state.message == ""
    assert checks == [compute_module.PAGE_RULES]                    # the page's rules, once
    assert all(state.result.values[k] == v for k, v in change.items())


def test_a_parameter_set_directly_is_checked_once(checks):
    """A widget bound to the scenario sets it directly (not through ``update``): also one check, of the
    page's rules (the budget included), and a value beyond the budget is rolled back by its label."""
    state = DashboardState()
    checks.clear()
    state.scenario.fa1 = -0.7
    assert checks == [compute_module.PAGE_RULES] and state.result.values["fa1"] == -0.7
    state.scenario.T_end = 60.0
    state.scenario.Ts = 0.0002                                      # 300 000 samples: over the page's budget
    assert "page's budget" in state.message and state.scenario.Ts == 0.001
    assert state.result.values["T_end"] == 60.0 and state.result.values["Ts"] == 0.001


def test_check_page_returns_the_frozen_scenario_the_computation_takes(checks):
    compute_module.SHARED.clear()                                   # computed here, not shared from another test
    s = Scenario(fa1=-0.7, ta1=1.5)
    frozen = check_page(s)
    assert isinstance(frozen, FrozenScenario) and dict(frozen) == s.values() and len(checks) == 1
    result = compute(frozen)
    assert len(checks) == 1 and result.sim.scenario is frozen and result.complete
    assert result.scenario is frozen                                # held once: no loose dict of values beside it
    assert not any(isinstance(getattr(result, f), dict) for f in result.__dataclass_fields__)
    assert result.values == s.values()
    compute_run(s)                                                  # a Scenario is checked, once
    assert len(checks) == 2
    assert check_page(frozen) is frozen and len(checks) == 3        # the page's rules on top of the library's
    with pytest.raises(ValueError, match="page's budget"):
        check_page(frozen.copy(T_end=PAGE_MAX_SAMPLES * 2e-3))


def test_a_slider_release_is_checked_once_computed_once_published_once(checks, monkeypatch):
    """Issue 34, a change's way (docs/design.md): slider -> controls -> state -> admission (checked, once) ->
    compute (once) -> state (published, once) -> views; the widgets' ranges are read from the same rules, and no
    step goes back to an earlier one (no second check, run or publication)."""
    import param

    import app.state as state_module
    from app.controls import Controls

    state = DashboardState()
    controls = Controls(state=state)
    runs, published = [], []
    real_run = state_module.compute_run
    monkeypatch.setattr(state_module, "compute_run", lambda s: runs.append(s) or real_run(s))
    state.param.watch(lambda e: published.append(e.new), "result")
    checks.clear()
    slider = controls.widgets["fa1"]
    with param.edit_constant(slider):
        slider.param.update(value=-0.5, value_throttled=-0.5)             # what the browser sends on release
    assert checks == [compute_module.PAGE_RULES] and len(runs) == 1 and len(published) == 1
    assert runs[0] is published[0].scenario and published[0].values["fa1"] == -0.5   # the checked values, computed
    assert state._admission.accepted == published[0].values and state.message == ""
