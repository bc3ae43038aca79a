"""Headless tests of the dashboard's state, views and helpers (no browser)."""
from __future__ import annotations

import numpy as np
import panel as pn
import param
import pytest
from bokeh.document import Document
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from bokeh.models import Range1d
from panel.io.state import set_curdoc

import app.compute as compute_module
import app.state as state_module
import ftc_core
from app.dashboard import Dashboard
from app.downsample import minmax_decimate
from app.export import run_csv
from app.presets import PRESETS
from app.query import read_link
from app.ranges import slider_range
from app.state import DashboardState

DYN_SEVERE = {"fa1": -0.7, "ta1": 1.5, "fa2": 0.0}


@pytest.fixture
def state():
    return DashboardState()


@pytest.fixture
def count_computes(monkeypatch):
    """The runs :class:`DashboardState` computed so far (calls of :func:`app.compute.compute_run`)."""
    calls = []
    real = state_module.compute_run

    def counting(scenario):
        calls.append(scenario.values() if isinstance(scenario, ftc_core.Scenario) else dict(scenario))
        return real(scenario)

    monkeypatch.setattr(state_module, "compute_run", counting)
    return calls


def test_initial_result(state):
    r = state.result
    assert state.message == ""
    assert r.sim.status == "ok"
    assert r.classification.fault_class in ftc_core.FAULT_CLASSES
    assert r.region.T_min.shape == (len(r.region.F2), len(r.region.F1))
    assert r.region.levels[0] == state.scenario.Tf and r.region.levels[-1] == state.scenario.Tf_max
    assert r.delay > 0 and r.cutoff > 0 and r.run_time > 0


def test_parameter_change_changes_result(state):
    before = state.result
    state.scenario.fa1 = 0.1
    after = state.result
    assert after is not before
    assert after.values["fa1"] == 0.1
    assert not np.allclose(after.sim.fault[:, 0], before.sim.fault[:, 0])
    assert not np.allclose(after.sim.u_free[:, 0], before.sim.u_free[:, 0])


def test_one_computation_per_change(state, count_computes):
    state.scenario.fa2 = 0.1
    assert len(count_computes) == 1
    state.load(PRESETS["severe"].values)                    # many parameters, one batch
    assert len(count_computes) == 2
    state.set_target(1.5, 2.0)                              # two parameters, one batch
    assert len(count_computes) == 3


def test_replan_adapts_reference(state):
    state.update(**DYN_SEVERE)
    plain = state.result
    assert plain.classification.fault_class == ftc_core.DYNAMICALLY_SEVERE
    assert not plain.replanned
    state.apply_replanning()
    r = state.result
    assert r.replanned and r.unadapted is not None
    c = r.classification
    assert c.t_r is not None
    after = r.sim.t > c.t_r + 0.5
    assert np.max(np.abs(r.sim.reference[after] - r.sim.reference_original[after])) > 1e-3
    assert r.sim.ref.arrival > r.sim.ref_original.arrival          # arrival postponed
    np.testing.assert_allclose(r.unadapted.reference, plain.sim.reference)


def test_change_after_replanning_runs_the_original_plan(state):
    state.update(**DYN_SEVERE)
    state.apply_replanning()
    assert state.result.replanned
    state.scenario.ta2 = 12.0
    assert not state.result.replanned and not state.scenario.replan


def test_auto_replan_keeps_replanning(state):
    state.update(**DYN_SEVERE)
    state.auto_replan = True
    assert state.result.replanned
    state.scenario.fa1 = -0.72
    assert state.result.replanned and state.scenario.replan
    state.auto_replan = False
    assert not state.result.replanned


def test_bad_combination_is_rolled_back(state):
    good = state.result
    state.scenario.Tf = state.scenario.Tf_max + 1.0
    assert "Tf" in state.message and "Tf_max" in state.message and "Back to" in state.message
    assert state.scenario.Tf == 6.0 and state.result is good           # the scenario shows what is plotted
    state.scenario.Tf = 7.0                                             # the next change is not blocked
    assert state.message == "" and state.result.values["Tf"] == 7.0


def test_a_rejected_value_does_not_freeze_the_page(state):
    # issue 7, item 4: T_f at its end (t_start + Tf > T_end) used to block every later change
    assert not state.update(Tf=19.5)
    assert "T_end" in state.message and state.scenario.Tf == 6.0
    assert state.update(fa1=0.2)
    assert state.message == "" and state.result.values["fa1"] == 0.2 and state.result.values["Tf"] == 6.0


def test_out_of_bounds_sets_message(state):
    good = state.result
    assert not state.update(fa1=100.0, fa2=0.1)
    assert "fa1" in state.message
    assert state.result is good and state.scenario.fa1 == 0.3 and state.scenario.fa2 == -0.2   # nothing half-applied


def test_a_diverged_run_is_shown_not_refused(state):
    # issue 18, item 2: a run that diverges is a result: kept in the scenario, shown up to its divergence
    assert state.update(fa1=-0.95, ta1=0.5, fa2=0.0)
    assert state.message == ""
    r = state.result
    assert r.complete and r.sim.status == "diverged" and r.outcome.verdict == ftc_core.FAILED
    assert (state.scenario.fa1, state.scenario.ta1, state.scenario.fa2) == (-0.95, 0.5, 0.0)
    assert r.values["fa1"] == -0.95 and r.sim.t[-1] < r.sim.diverged_at      # the record stops there


def test_a_link_that_diverges_keeps_all_its_values(state):
    # issue 18, item 2: ?fa2=0.5&ta2=3&fa1=0.1&ta1=12 lost all four values, the harmless fa1=0.1 too
    state.apply_each({"fa2": 0.5, "ta2": 3.0, "fa1": 0.1, "ta1": 12.0})
    assert state.message == ""
    assert {k: state.result.values[k] for k in ("fa2", "ta2", "fa1", "ta1")} == \
        {"fa2": 0.5, "ta2": 3.0, "fa1": 0.1, "ta1": 12.0}
    assert state.result.sim.diverged_at == pytest.approx(8.44, abs=0.01)


def test_a_link_names_the_invalid_value_and_keeps_the_rest(state):
    state.apply_each({"fa2": 0.5, "ta2": 3.0, "fa1": 100.0, "ta1": 12.0})
    assert "F_a,1" in state.message and "fa2" not in state.message
    assert (state.scenario.fa2, state.scenario.ta2, state.scenario.ta1, state.scenario.fa1) == (0.5, 3.0, 12.0, 0.3)


@pytest.mark.parametrize("values", [{"fa2": 0.6}, {"loss1": 0.99}, {"loss2": 0.99}, {"F2_target": 5.0},
                                    {"S1": 0.1}, {"S2": 0.1}])
def test_the_slider_ends_that_diverge_show_their_run(state, values):
    # issue 18, item 2: six slider ends were refused with "run diverged ... back to ..."
    assert state.update(**values) and state.message == ""
    r = state.result
    assert r.sim.status == "diverged" and all(r.values[k] == v for k, v in values.items())


def test_rejection_fires_the_event(state):
    fired = []
    state.param.watch(lambda e: fired.append(e), "rejected")
    state.update(Tf=19.5)
    assert len(fired) == 1


def test_a_click_on_a_diverging_target_shows_its_run(state):
    # issue 18, item 2 (it was issue 7, item 6: refused): the target moves and the run shows where it failed
    assert state.set_target(1.25, 5.0)                       # u2* far beyond S2: F1 is driven to 0
    assert state.message == ""
    assert (state.scenario.F1_target, state.scenario.F2_target) == (1.25, 5.0)
    assert state.result.values["F2_target"] == 5.0 and state.result.sim.status == "diverged"


def test_unexpected_failure_is_a_message(state, monkeypatch):
    good = state.result

    def broken(scenario):
        raise RuntimeError("boom")

    monkeypatch.setattr(compute_module, "simulate", broken)
    compute_module.SHARED.clear()                            # fa1 = 0.2 computed, not shared from another test
    state.scenario.fa1 = 0.2
    assert "RuntimeError" in state.message and "boom" in state.message
    assert state.result is good and state.scenario.fa1 == 0.3


def test_link_values_applied_one_by_one(state):
    state.apply_each({"fa1": 0.25, "S1": -3.0})
    assert state.scenario.fa1 == 0.25
    assert state.scenario.S1 == 1.0
    assert "S1" in state.message


def test_a_refused_link_value_names_its_label_and_range(state):
    # what Location does with ?Tf=19.5: the scenario's parameter is set directly
    state.scenario.Tf = 19.5
    assert state.message.startswith("Desired transfer time T_f [s] = 19.5 is not allowed: it must be in "
                                    "[0.1, 15] now")           # min(T_end - t_start, Tf_max) beside the others
    assert state.scenario.Tf == 6.0 and state.message.endswith("Back to Desired transfer time T_f [s] = 6.")


def test_link_values_that_fit_together_are_kept(state):
    # ?Tf=16&fa1=0.2 sets both at once: fa1 is kept, Tf (beyond Tf_max = 15) is named with its range
    state.scenario.param.update(Tf=16.0, fa1=0.2)
    assert (state.scenario.Tf, state.scenario.fa1) == (6.0, 0.2) and state.result.values["fa1"] == 0.2
    assert "Desired transfer time T_f [s] = 16 is not allowed: it must be in [0.1, 15] now" in state.message
    # values valid only together are applied together, whatever their order in the link
    state.apply_each({"Tf": 25.0, "T_end": 30.0, "Tf_max": 40.0, "fa1": 0.25, "S1": -3.0})
    assert (state.scenario.Tf, state.scenario.T_end, state.scenario.Tf_max, state.scenario.fa1) == (25, 30, 40, 0.25)
    assert state.result.values["Tf"] == 25.0 and "S1" in state.message and "Tf" not in state.message


LINK_PARAMETERS = {k: ftc_core.Scenario.param[k] for k in ftc_core.Scenario.param if k != "name"}


@pytest.mark.parametrize("query, kept", [("?Tf=1e-100&fa1=5", {"fa1": 5.0}), ("?Tf=0.001", {}),
                                         ("?Tf=15.01&fa1=-2", {"fa1": -2.0})])
def test_a_link_value_beyond_its_slider_is_refused_by_label_and_range(state, query, kept):
    # issue 30, item 5: Tf=1e-100 answered "Fa must be finite, got nan" and dropped fa1=5; Tf=0.001 was
    # taken silently, below the range [0.1, 15] that the refusals quote
    values, refused = read_link(query, LINK_PARAMETERS, lambda name: slider_range(state.scenario.values(), name,
                                                                                     soft=False))
    assert refused == []                                     # well-formed numbers: the range decides
    state.apply_each(values)
    asked = query.split("Tf=")[1].split("&")[0]
    assert state.message.startswith(f"Some values of the link were ignored: Desired transfer time T_f [s] = "
                                    f"{float(asked):g} is not allowed: it must be in [0.1, 15] now"), state.message
    assert "Fa " not in state.message and "nan" not in state.message
    assert state.scenario.Tf == 6.0 and state.result.values["Tf"] == 6.0
    assert {k: state.scenario.values()[k] for k in kept} == kept == {k: state.result.values[k] for k in kept}


def test_a_link_value_at_its_sliders_end_is_kept(state):
    state.apply_each({"Tf": 0.1, "T_win": 0.3})               # the first step, and an end off the soft range
    assert state.message == "" and (state.result.values["Tf"], state.result.values["T_win"]) == (0.1, 0.3)


def test_set_target_rounds_and_clips(state):
    assert state.set_target(1.234, -99.0)
    lo, hi = state.scenario.param.F2_target.softbounds
    assert state.scenario.F1_target == pytest.approx(1.25)
    assert state.scenario.F2_target == pytest.approx(lo)


def test_a_second_click_at_the_same_point_runs_nothing(state, count_computes):
    assert state.set_target(3.0, 1.5)                        # a double click: the tap ...
    assert state.set_target(3.0, 1.5)                        # ... then the double tap, at the same point
    assert len(count_computes) == 1 and state.result.values["F1_target"] == 3.0


@pytest.mark.parametrize("key, expected", [("accommodable", ftc_core.ACCOMMODABLE),
                                           ("dynamically_severe", ftc_core.DYNAMICALLY_SEVERE),
                                           ("severe", ftc_core.SEVERE),
                                           ("figs_6_7", ftc_core.DYNAMICALLY_SEVERE),
                                           ("no_fault", ftc_core.NO_FAULT)])
def test_presets_show_their_class(state, key, expected):
    state.load(PRESETS[key].values)
    assert state.message == ""
    assert state.result.classification.fault_class == expected


def test_every_preset_loads(state):
    for key, preset in PRESETS.items():
        state.load(preset.values)
        assert state.message == "", key
    state.load(PRESETS["figs_6_7"].values)
    assert state.result.replanned
    state.load(PRESETS["severe"].values)
    assert state.result.classification.new_target is not None


def test_views_update_sources_in_place():
    d = Dashboard()
    sources = {v.source for v in (d.outputs, d.inputs, d.faults, d.compare)}
    figures = [v.figure for v in (d.outputs, d.inputs, d.faults, d.compare, d.regions, d.tolerance)]
    fa_before = list(d.faults.source.data["fa1"])
    contours_before = d.regions.contours.data["xs"]
    d.state.scenario.fa1 = -0.4
    assert {v.source for v in (d.outputs, d.inputs, d.faults, d.compare)} == sources
    assert [v.figure for v in (d.outputs, d.inputs, d.faults, d.compare, d.regions, d.tolerance)] == figures
    assert list(d.faults.source.data["fa1"]) != fa_before
    assert d.regions.contours.data["xs"] is not contours_before
    assert d.tolerance.current.data["x"] == [-0.4]
    assert len(d.outputs.source.data["t"]) <= 1200


def test_views_share_the_time_axis():
    d = Dashboard()
    ranges = {id(v.figure.x_range) for v in (d.outputs, d.inputs, d.faults, d.compare)}
    assert len(ranges) == 1


def test_status_and_badge_follow_replanning():
    d = Dashboard()
    d.state.update(**DYN_SEVERE)
    before = d.status.badge.object
    assert "DYNAMICALLY SEVERE" in before
    d.state.apply_replanning()
    assert d.status.badge.object != before and "replanned" in d.status.badge.object
    assert d.controls.replan_button.disabled


def test_message_shown_in_page():
    d = Dashboard()
    d.state.scenario.eps1 = 2.0
    assert d.status.alert.visible and "eps1" in d.status.alert.object
    assert d.state.scenario.eps1 == 0.05                      # rolled back
    d.state.scenario.eps1 = 0.1                               # the next accepted change clears it
    assert not d.status.alert.visible


def test_csv_export(state):
    state.update(**DYN_SEVERE)
    state.apply_replanning()
    text = run_csv(state.result).getvalue()
    lines = text.splitlines()
    header = next(line for line in lines if not line.startswith("#"))
    assert header.startswith("t,x1,x2,x3")
    assert "u1_free_original_plan" in header
    rows = [line for line in lines if not line.startswith("#")][1:]
    assert len(rows) == len(state.result.sim.t)
    assert "# fault_class = dynamically severe" in text
    assert "# event 1: t_d = " in text and "class = dynamically severe" in text and "decisive" in text
    assert f"# verdict = {state.result.outcome.verdict}" in text


def test_contour_labels_are_rounded_apart_and_off_the_edges():
    # issue 7, item 7: "6.66667 s" and labels on top of each other or cut at the plot's edge
    from app.views.regions import level_labels, level_lines

    state = DashboardState()
    assert state.update(Tf=6.7, Tf_max=13.3)
    r = state.result.region
    lines = level_lines(r.F1, r.F2, r.T_min, r.levels)
    span = (r.F1[-1] - r.F1[0], r.F2[-1] - r.F2[0])
    labels = level_labels(lines, [(1.0, 2.0), (2.0, 2.5)], (r.F1[0], r.F2[0]), span)
    assert all(len(t.split()[0].replace(".", "")) <= 3 and t.endswith(" s") for t in labels["text"])
    pts = np.column_stack([labels["x"], labels["y"]])
    rel = (pts - [r.F1[0], r.F2[0]]) / span
    assert np.all((rel > 0.03) & (rel < 0.97))                               # off the edges
    d = np.linalg.norm((pts[:, None] - pts[None]) / span, axis=2) + np.eye(len(pts))
    assert d.min() > 0.05                                                   # apart from each other


def test_minmax_decimate_keeps_extremes():
    t = np.linspace(0, 1, 20_001)
    y = np.sin(40 * t)
    y[12_345] = 5.0                                          # a one-sample spike
    td, cols = minmax_decimate(t, {"y": y, "nan": np.full_like(t, np.nan)}, max_points=1000)
    assert len(td) <= 1000 and len(cols["y"]) == len(td)
    assert cols["y"].max() == 5.0 and cols["y"].min() == y.min()
    assert np.all(np.diff(td) >= 0)
    assert np.all(np.isnan(cols["nan"]))
    short_t, short = minmax_decimate(t[:10], {"y": y[:10]})
    assert len(short_t) == 10 and np.array_equal(short["y"], y[:10])


def _bucket_extremes(y: np.ndarray, max_points: int) -> np.ndarray:
    """What min-max decimation keeps, written plainly: per bucket the first minimum and the first
    maximum of its numbers (NaN skipped), the earlier first; an all-NaN bucket gives NaN."""
    n, buckets = len(y), max_points // 2
    if n <= max_points:
        return y
    width = -(-n // buckets)
    out = []
    for b in range(buckets):
        lo = min(b * width, n - 1)
        seg = y[lo:max(min((b + 1) * width, n), lo + 1)]
        idx = np.flatnonzero(~np.isnan(seg))
        if idx.size == 0:
            out += [np.nan, np.nan]
            continue
        i_min, i_max = idx[np.argmin(seg[idx])], idx[np.argmax(seg[idx])]
        out += [seg[min(i_min, i_max)], seg[max(i_min, i_max)]]
    return np.array(out)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, st.integers(11, 300),
              elements=st.one_of(st.floats(-1e3, 1e3), st.sampled_from([np.nan, np.inf, -np.inf, 0.0]))),
       st.integers(2, 10).map(lambda k: 2 * k))
def test_minmax_decimate_keeps_each_buckets_first_extremes_in_order(y, max_points):
    t = np.arange(len(y), dtype=float)
    _, cols = minmax_decimate(t, {"y": y}, max_points=max_points)
    assert np.array_equal(cols["y"], _bucket_extremes(y, max_points), equal_nan=True)


def test_badge_says_what_replanning_did(state):
    from app.views.status import badge_text

    state.apply_replanning()                                     # defaults: accommodable
    assert "plan kept" in badge_text(state.result)
    state.load(PRESETS["severe"].values)
    state.apply_replanning()
    assert "new target" in badge_text(state.result)
    assert state.result.sim.ref.target == pytest.approx(state.result.classification.new_target)


def test_every_scenario_parameter_has_a_widget():
    from app.controls import ADVANCED, SECTIONS

    shown = set(ADVANCED).union(*SECTIONS.values()) | {"replan"}          # replan: the button
    assert shown == {p for p in ftc_core.Scenario.param if p != "name"}


def test_loss_of_effectiveness_changes_the_run(state):
    before = state.result
    state.scenario.loss1 = 0.3
    assert state.message == ""
    assert not np.allclose(state.result.sim.u[:, 0], before.sim.u[:, 0])


# --- in the background (a served page): off the event loop, latest wins, two phases (issue 8) -------

class ManualPool:
    """Stands in for the worker pool: runs the submitted jobs when told to."""

    def __init__(self):
        self.jobs = []
        self.updates = 0                                        # updates made without a job (FairPool.updated)

    def submit(self, fn):
        self.jobs.append(fn)

    def updated(self):
        self.updates += 1

    def run_next(self):
        self.jobs.pop(0)()


class LoopDocument(Document):
    """A Bokeh document whose event-loop callbacks are queued in order and run by :func:`run_loop`."""

    def __init__(self):
        super().__init__()
        self.next_ticks, self.timeouts = [], []

    def add_next_tick_callback(self, callback):
        self.next_ticks.append(callback)

    def add_timeout_callback(self, callback, timeout_milliseconds):
        self.timeouts.append(callback)


def run_loop(doc: LoopDocument, timeouts: bool = False) -> None:
    """Run the queued next-tick callbacks in order (and the time-outs first, if asked)."""
    while timeouts and doc.timeouts:
        doc.timeouts.pop(0)()
    while doc.next_ticks:
        doc.next_ticks.pop(0)()


@pytest.fixture
def served(monkeypatch):
    """A background DashboardState on a bare Bokeh document, with a manual worker pool (nothing shared
    from another test: a run already shared would be shown at once, without a job)."""
    compute_module.SHARED.clear()
    pool = ManualPool()
    monkeypatch.setattr(state_module, "WORKERS", pool)
    doc = LoopDocument()
    state = DashboardState(background=True, doc=doc)
    assert state.result is None and len(pool.jobs) == 1     # the first run is queued, not computed
    pool.run_next()
    run_loop(doc)
    assert state.result is not None and state.result.complete
    return state, pool, doc


@pytest.fixture
def loading(monkeypatch):
    """``(state, pool, doc, render)``: a background DashboardState of a served page that the browser
    has not rendered yet, a manual worker pool, and ``render()``, what the browser's
    ``document_ready`` triggers."""
    pool = ManualPool()
    monkeypatch.setattr(state_module, "WORKERS", pool)
    doc = LoopDocument()
    pn.state._loaded[doc] = False                            # served, not rendered yet
    with set_curdoc(doc):
        state = DashboardState(background=True)
    return state, pool, doc, lambda: pn.state._schedule_on_load(doc, None)


def test_background_publishes_the_run_first_when_its_regions_are_late(served):
    state, pool, doc = served
    phases = []
    state.param.watch(lambda e: phases.append(e.new.complete), "result")
    state.update(fa1=0.1)
    assert state.result.values["fa1"] == 0.3                 # nothing computed on the caller's thread
    pool.run_next()
    doc.next_ticks.pop(0)()                                  # the run is ready: it waits FIRST_WAIT_MS ...
    run_loop(doc, timeouts=True)                             # ... which end before the regions' callback runs
    assert phases == [False, True]                           # time series first, regions after
    assert state.result.values["fa1"] == 0.1 and state.result.complete


def test_a_run_already_shared_is_shown_in_the_change_itself_without_a_job(served):
    """A lecture's followers (``at_once_if_shared``, as ``Dashboard.go_to`` does): the scenario another page has computed is published on the loop at once,
    in the change's own patch, with no job, no wait and no busy mark; a new one still goes to the pool."""
    state, pool, doc = served
    other = DashboardState(background=True, doc=LoopDocument())
    other.update(fa1=0.15)
    pool.run_next()                                          # the other page's first run ...
    run_loop(other._doc)
    pool.run_next()                                          # ... then fa1 = 0.15, now shared
    run_loop(other._doc, timeouts=True)
    assert other.result.values["fa1"] == 0.15 and other.result.complete and not pool.jobs
    busy = []
    state.param.watch(lambda e: busy.append(e.new), "updating_run")
    with state.at_once_if_shared():
        state.update(fa1=0.15)
    assert state.result is other.result and not pool.jobs and busy == []
    assert pool.updates == 1                                 # an update for the classroom's pauses all the same
    run_loop(doc, timeouts=True)
    assert busy == [] and state.result is other.result
    with state.at_once_if_shared():
        state.update(fa1=0.05)                               # computed by nobody yet: a job
    assert len(pool.jobs) == 1 and state.result is other.result


def test_a_shared_run_outside_a_followed_change_still_goes_to_the_pool(served):
    """A student's own burst of changes is coalesced by the pool (latest wins) even when its runs are
    shared: only a followed change (``at_once_if_shared``) is shown at once."""
    state, pool, doc = served
    state.update(fa1=0.15)
    pool.run_next()
    run_loop(doc, timeouts=True)
    shown = state.result
    state.update(fa1=0.3)                                    # the first run's, shared, but not followed
    assert len(pool.jobs) == 1 and state.result is shown


def test_regions_ready_within_the_wait_go_out_with_the_run(served):
    state, pool, doc = served
    phases = []
    state.param.watch(lambda e: phases.append(e.new.complete), "result")
    state.update(fa1=0.1)
    pool.run_next()
    run_loop(doc)                                            # both phases done before the wait ends
    run_loop(doc, timeouts=True)                             # then the run's own publication is void
    assert phases == [True]                                  # one publication: one patch, one redraw
    assert state.result.values["fa1"] == 0.1


def test_changes_during_a_run_are_coalesced_latest_wins(served, count_computes):
    state, pool, doc = served
    for k in range(10):                                      # a fast drag: ten releases while the first runs
        state.update(fa1=0.01 * (k + 1))
    assert len(pool.jobs) == 1                               # one computation in flight, none queued behind it
    pool.run_next()
    run_loop(doc)
    assert len(pool.jobs) == 1                               # then only the latest is started
    pool.run_next()
    run_loop(doc)
    assert [c["fa1"] for c in count_computes] == [pytest.approx(0.01), pytest.approx(0.1)]
    assert state.result.values["fa1"] == pytest.approx(0.1) and state.scenario.fa1 == pytest.approx(0.1)


def test_a_stale_result_is_never_published(served):
    state, pool, doc = served
    shown = []
    state.param.watch(lambda e: shown.append(e.new.values["fa1"]), "result")
    state.update(fa1=0.11)
    state.update(fa1=0.22)                                   # arrives while 0.11 runs
    pool.run_next()
    run_loop(doc)
    pool.run_next()
    run_loop(doc)
    assert 0.11 not in shown and shown[-1] == 0.22


def test_a_diverging_latest_change_is_shown_in_the_background(served):
    state, pool, doc = served
    assert state.update(F1_target=1.25, F2_target=5.0)
    pool.run_next()
    run_loop(doc)
    assert state.message == "" and state.result.sim.status == "diverged"
    assert (state.scenario.F1_target, state.scenario.F2_target) == (1.25, 5.0) == \
        (state.result.values["F1_target"], state.result.values["F2_target"])
    assert not state.updating_run and not state.updating_regions


def test_a_late_run_shows_busy_views(served):
    state, pool, doc = served
    state.update(fa1=0.15)
    run_loop(doc, timeouts=True)                             # the busy delay passes before the run is done
    assert state.updating_run and state.updating_regions
    pool.run_next()
    run_loop(doc)
    assert not state.updating_run and not state.updating_regions


def test_a_refusal_outlives_the_run_that_was_in_flight(served):
    # a link's bad value refused while the first run computes: publishing that run keeps the message
    state, pool, doc = served
    state.update(fa1=0.12)                                   # in flight
    assert not state.update(Ts=1e-5)                         # beyond the page's budget: refused at once
    assert "budget" in state.message
    pool.run_next()
    run_loop(doc)
    assert state.result.values["fa1"] == 0.12 and "budget" in state.message
    state.update(fa1=0.13)                                   # the next accepted change clears it
    pool.run_next()
    run_loop(doc)
    assert state.message == ""


def test_a_first_phase_arriving_after_the_complete_result_is_ignored(served):
    # before a session exists, Bokeh may replay queued callbacks out of order
    state, pool, doc = served
    state.update(fa1=0.14)
    pool.run_next()
    first, done = doc.next_ticks                             # the run's two callbacks, swapped
    doc.next_ticks[:] = []
    done()
    first()
    assert state.result.complete and state.result.values["fa1"] == 0.14


def test_a_served_page_computes_once_it_has_been_rendered(loading):
    # results posted before the browser rendered the page could be lost or replayed out of order
    state, pool, doc, render = loading
    state.scenario.fa1 = 0.16                                # a link's value, set while the page loads
    assert pool.jobs == [] and state.result is None          # nothing computed before the page is there
    render()
    assert len(pool.jobs) == 1                               # then one run, of the latest values
    pool.run_next()
    run_loop(doc)
    assert state.result.complete and state.result.values["fa1"] == 0.16


def test_a_refusal_rolls_back_to_the_request_in_flight(served):
    # an accepted change still computing is not undone by a refused one made meanwhile
    state, pool, doc = served
    state.update(fa1=0.2)                                    # accepted, in flight
    state.scenario.Tf = 16.0                                 # refused (Tf_max = 15), e.g. from a link
    assert state.scenario.Tf == 6.0 and state.scenario.fa1 == 0.2
    pool.run_next()
    run_loop(doc)
    assert state.result.values["fa1"] == 0.2 == state.scenario.fa1   # the sliders show what is plotted


def test_a_link_refused_before_the_first_result_keeps_its_good_values(loading):
    # a served page computes nothing before it is rendered; the link is applied (and re-applied when
    # the browser reports its URL) meanwhile: the refusal of Tf must not undo fa1
    state, pool, doc, render = loading
    state.scenario.param.update(Tf=16.0, fa1=0.2)            # ?Tf=16&fa1=0.2
    state.scenario.Tf = 16.0                                 # the same link once more
    assert (state.scenario.Tf, state.scenario.fa1) == (6.0, 0.2) and "T_f" in state.message
    render()
    pool.run_next()
    run_loop(doc)
    assert state.result.values["fa1"] == 0.2 and state.result.values["Tf"] == 6.0


def test_a_first_run_beyond_the_budget_keeps_its_message(loading):
    # ?Ts=0.00001: valid for the scenario, refused by the page's budget as it is set, before any
    # result is shown: the defaults are computed instead, and their result keeps the message
    state, pool, doc, render = loading
    state.scenario.Ts = 1e-5                                 # the link, before the page is rendered
    assert "budget" in state.message and state.scenario.Ts == 0.001
    render()
    pool.run_next()
    run_loop(doc)
    assert pool.jobs == [] and state.result.values["Ts"] == 0.001 and "budget" in state.message


def test_a_small_first_run_is_sent_with_the_page(loading):
    # computed while the page is built: the page leaves with its plots filled (no second drawing)
    state, pool, doc, render = loading
    state.scenario.fa1 = 0.16                                # a link's value, set while the page loads
    state.settle_first()
    assert state.result.complete and state.result.values["fa1"] == 0.16
    assert pool.jobs == [] and doc.next_ticks == []          # nothing posted to a session not there yet
    render()
    assert pool.jobs == []                                   # rendered: nothing is left to compute


def test_a_large_first_run_waits_for_the_rendered_page(loading):
    state, pool, doc, render = loading
    state.scenario.param.update(T_end=60.0, Ts=0.0005)       # 120 000 samples: in the budget, not inline
    assert 60.0 / 0.0005 > state_module.INLINE_MAX_SAMPLES
    state.settle_first()
    assert state.result is None and pool.jobs == []
    render()
    pool.run_next()
    run_loop(doc)
    assert state.result.values["T_end"] == 60.0 and state.result.complete


def test_a_first_run_refused_as_the_page_is_built_keeps_its_message(loading):
    # T_win / Ts = 2500 samples per window: beyond the page's budget, refused as the link sets it (the
    # page's rules are checked then, once); the link's other value fits and is computed with the page
    state, pool, doc, render = loading
    state.scenario.param.update(Ts=0.0004, T_win=1.0)
    assert "budget" in state.message and "Estimator window T_win [s] = 1" in state.message
    assert (state.scenario.Ts, state.scenario.T_win) == (0.0004, 0.1)
    state.settle_first()
    render()
    while pool.jobs:
        pool.run_next()
        run_loop(doc)
    assert (state.result.values["Ts"], state.result.values["T_win"]) == (0.0004, 0.1)
    assert "budget" in state.message


def test_regions_that_fail_do_not_let_their_run_show_later(served, monkeypatch):
    # the run waits FIRST_WAIT_MS for its regions; if the regions fail meanwhile, the change is rolled
    # back to what is shown, and the waiting run must not be published over the roll-back
    state, pool, doc = served

    def broken(result, scenario):
        raise RuntimeError("no regions")
    monkeypatch.setattr(state_module, "complete", broken)
    state.update(fa1=0.2)
    pool.run_next()
    run_loop(doc)                                            # the run is ready, then its regions fail
    run_loop(doc, timeouts=True)                             # the run's wait ends
    assert "no regions" in state.message and state.scenario.fa1 == 0.3
    assert state.result.values["fa1"] == 0.3 == state.scenario.fa1   # what is plotted is what is set


# --- issue 18, item 1: the regions follow the reference family ------------------------------------------------
def test_the_regions_follow_the_reference_family():
    # ?family=quintic&Tf=4&fa1=0&fa2=0: the page's quintic map was the Bezier map
    from app.compute import compute_region
    from app.views.regions import RegionsView

    state = DashboardState()
    assert state.update(family="quintic", Tf=4.0, fa1=0.0, fa2=0.0)
    region = state.result.region
    G1, G2 = np.meshgrid(region.F1, region.F2)
    lo, hi = ftc_core.nominal_limits(state.scenario)
    quintic = ftc_core.min_transfer_time((1.0, 2.0), G1, G2, lo, hi, family=ftc_core.QUINTIC)
    bezier = ftc_core.min_transfer_time((1.0, 2.0), G1, G2, lo, hi, family=ftc_core.BEZIER)
    assert np.array_equal(region.T_min, quintic) and np.array_equal(region.T_min_fault_free, quintic)
    assert not np.array_equal(region.T_min, bezier)
    T = ftc_core.min_transfer_time((1.0, 2.0), 2.0, 2.5, lo, hi, family=ftc_core.QUINTIC)
    assert T == pytest.approx(3.37, abs=0.01) and state.result.classification.fault_class == ftc_core.NO_FAULT
    view = RegionsView(state=state)
    assert "quintic" in view.caption.object and "Bézier" not in view.caption.object
    assert np.array_equal(compute_region(state.scenario.copy(family="bezier"), (0, 0)).T_min, bezier)
    state.set_target(2.5, 2.0)                                # the click: the quintic map, after it too
    assert state.result.region.family == "quintic" and state.scenario.family == "quintic"


# --- issue 18, items 2 and 6: what the plots show ----------------------------------------------------------------
def test_a_diverged_run_is_cut_and_marked_where_it_diverged():
    from app.views.timeseries import InputsView, OutputsView

    state = DashboardState()
    assert state.update(fa2=0.5, ta2=3.0, fa1=0.1, ta1=12.0)
    at = state.result.sim.diverged_at
    for cls in (OutputsView, InputsView):
        view = cls(state=state, x_range=Range1d(0, 1))
        assert view.diverged.visible and view.diverged.location == at
        assert view.diverged_label.text == f"diverged at {at:.2f} s"
        assert max(view.source.data["t"]) < at                      # the plots stop there
    assert state.update(fa1=0.3, ta1=4.0, fa2=-0.2, ta2=10.0)      # a run that does not diverge: no marker
    assert not view.diverged.visible


@pytest.mark.parametrize("values, view_name, column", [({"Tf": 3.0}, "InputsView", "u2_free"),
                                                        (PRESETS["figs_6_7"].values, "ComparisonView", "u1_without")])
def test_the_inputs_range_never_cuts_a_curve(values, view_name, column):
    # issue 18, item 6: +-1.6 S cut u2' = 1.83 at Tf = 3 and the original u1' = 2.24 of Figs. 6-7
    import app.views.timeseries as ts

    state = DashboardState()
    assert state.update(**values)
    view = getattr(ts, view_name)(state=state, x_range=Range1d(0, 1))
    y = np.asarray(view.source.data[column], dtype=float)
    peak = np.nanmax(np.abs(y))
    assert peak > 1.6 * max(state.scenario.S1, state.scenario.S2)    # the case of the issue
    assert view.figure.y_range.start < np.nanmin(y) and np.nanmax(y) < view.figure.y_range.end


def test_the_regions_legend_shows_the_plan_infeasible_marker():
    from app.style import CLASS_MARKERS, INFEASIBLE
    from app.views.regions import RegionsView

    view = RegionsView(state=DashboardState())
    items = {getattr(item.label, "value", None): item for item in view.figure.legend[0].items}
    assert INFEASIBLE in items
    assert items[INFEASIBLE].renderers[0].glyph.marker == CLASS_MARKERS[INFEASIBLE]


def test_the_confusion_counts_are_readable_on_their_cells():
    # issue 18, item 6: black counts on the darkest blue cells
    import holoviews as hv
    from bokeh.models import ColumnDataSource
    from test_campaign import synthetic

    from app.views.campaign import CampaignView, count_ink

    view = CampaignView(state=DashboardState())
    # 9 runs accommodable and tracked, 1 severe and failed, of 10 cases
    result = synthetic({"offline_class": [0] * 9 + [2], "verdict": [0] * 9 + [2]},
                       {"fa1": list(np.linspace(0, 0.4, 5)), "fa2": [0.0, 0.1]})
    with param.edit_constant(view):
        view.result = result
    fig = hv.render(view._confusion_element())
    sources = {m.name: m.data for m in fig.select({"type": ColumnDataSource}) if m.name}
    white, black = (sources[f"campaign_counts_{ink}"] for ink in ("white", "black"))
    assert list(white["runs"]) == ["9"]                             # the darkest cell
    assert "1" in list(black["runs"]) and "0" in list(black["runs"])
    assert count_ink(0, 9) == "black" and count_ink(9, 9) == "white"


def test_the_csv_of_a_diverged_run_says_where_it_stops():
    state = DashboardState()
    state.apply_each({"fa2": 0.5, "ta2": 3.0, "fa1": 0.1, "ta1": 12.0})
    text = run_csv(state.result).getvalue()
    sim = state.result.sim
    assert "# status = diverged\n" in text and f"# diverged_at = {sim.diverged_at}\n" in text
    assert "# fa1 = 0.1\n" in text and "FAILED \u2014 diverged at t = 8.44 s" in text
    assert text.count("\n") - sum(line.startswith("#") for line in text.splitlines()) == len(sim.t) + 1


def test_a_click_enters_the_target_on_the_sliders_grid(state):
    # issue 18, item 3: 29 * 0.05 is 1.4500000000000002 in binary floating point; the target is 1.45
    assert state.set_target(1.4500001, 2.3000004)
    assert (repr(state.scenario.F1_target), repr(state.scenario.F2_target)) == ("1.45", "2.3")
