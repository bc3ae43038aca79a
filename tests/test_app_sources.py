"""A view's new data goes to the page as a patch of the changed columns when only values changed
(app/views/sources.py): BokehJS then rebuilds no legend, and unchanged columns are not sent; a
property is set only when its value changes."""
from __future__ import annotations

import numpy as np
import panel as pn
import pytest
from bokeh.document import Document
from bokeh.document.events import ColumnDataChangedEvent, ColumnsPatchedEvent, ModelChangedEvent
from bokeh.models import ColumnDataSource, Label

from app.dashboard import Dashboard
from app.views.sources import replace_data, same_values, set_changed


def recorded(doc: Document) -> list:
    events = []
    doc.callbacks.on_change(events.append)
    return events


def source_in_doc(data: dict) -> tuple[ColumnDataSource, list]:
    source = ColumnDataSource(data=data)
    doc = Document()
    doc.add_root(source)
    return source, recorded(doc)


def of(events: list, source: ColumnDataSource) -> list:
    return [e for e in events if getattr(e, "model", None) is source]


def f32(*values) -> np.ndarray:
    return np.array(values, dtype=np.float32)


def test_changed_values_are_patched_and_unchanged_columns_not_sent():
    source, events = source_in_doc({"t": f32(0, 1, 2), "y": f32(1, 2, 3), "z": f32(np.nan, np.nan, np.nan)})
    replace_data(source, {"t": f32(0, 1, 2), "y": f32(4, 5, 6), "z": f32(np.nan, np.nan, np.nan)})
    [event] = of(events, source)
    assert isinstance(event, ColumnsPatchedEvent)
    assert sorted(event.patches) == ["y"]                         # t and the NaN column unchanged: not sent
    assert source.data["y"].tolist() == [4, 5, 6] and source.data["t"].tolist() == [0, 1, 2]


def test_nothing_is_sent_when_nothing_changed():
    source, events = source_in_doc({"x": [1.0], "y": [2.0]})
    replace_data(source, {"x": [1.0], "y": [2.0]})
    assert of(events, source) == []


def test_another_length_or_column_set_replaces_the_data():
    source, events = source_in_doc({"t": f32(0, 1), "y": f32(1, 2)})
    replace_data(source, {"t": f32(0, 1, 2), "y": f32(1, 2, 3)})
    replace_data(source, {"t": f32(0, 1, 2), "w": f32(1, 2, 3)})
    assert [type(e) for e in of(events, source)] == [ColumnDataChangedEvent, ColumnDataChangedEvent]
    assert list(source.data) == ["t", "w"]


def test_a_changed_legend_column_replaces_the_data():
    # the legend's entries come from that column: BokehJS rebuilds them only on a replacement
    lines = {"xs": [np.arange(3.0)], "ys": [np.arange(3.0)], "label": ["6 s (T_f)"]}
    source, events = source_in_doc(dict(lines))
    replace_data(source, {**lines, "ys": [np.ones(3)]}, legend_columns=("label",))
    replace_data(source, {**lines, "label": ["7 s (T_f)"]}, legend_columns=("label",))
    assert [type(e) for e in of(events, source)] == [ColumnsPatchedEvent, ColumnDataChangedEvent]
    assert source.data["label"] == ["7 s (T_f)"]


def test_a_source_that_stays_empty_is_not_sent():
    source, events = source_in_doc({"x": [], "y": []})
    replace_data(source, {"x": [], "y": []})
    assert of(events, source) == []
    replace_data(source, {"x": [1.0], "y": [2.0]})
    assert [type(e) for e in of(events, source)] == [ColumnDataChangedEvent]


def test_only_the_properties_that_change_are_set(monkeypatch):
    label = Label(x=1.0, y=2.0, text="t_r", visible=False)
    doc = Document()
    doc.add_root(label)
    events = recorded(doc)
    given = []
    validate = type(label).lookup("text").property.prepare_value
    monkeypatch.setattr(type(label).lookup("text").property, "prepare_value",
                        lambda owner, name, value: given.append(value) or validate(owner, name, value))
    set_changed(label, x=1, y=2.0, text="t_r")                   # the same values: 1 == 1.0 for a number
    assert events == [] and given == []
    set_changed(label, x=3.5, text="t_r")
    assert [(e.attr, e.new) for e in events if isinstance(e, ModelChangedEvent)] == [("x", 3.5)] and given == []
    with pytest.raises(ValueError, match="visible"):            # a flag is not a number: 0 is not False,
        set_changed(label, visible=0)                           # and Bokeh still validates what is set
    set_changed(label, text="arrival")
    assert label.text == "arrival" and given == ["arrival"]


def test_same_values_compares_ragged_cells_and_nan():
    assert same_values([np.array([1.0, np.nan])], [np.array([1.0, np.nan])])
    assert not same_values([np.array([1.0, 2.0])], [np.array([1.0, 2.0, 3.0])])
    assert not same_values([np.array([1.0])], [1.0])
    assert same_values(["a", 1.0], ["a", 1.0])


@pytest.fixture()
def dashboard():
    d = Dashboard()
    doc = Document()
    doc.add_root(pn.panel(d.main_area()).get_root(doc))
    d.faults                                                        # the faults tab, shown on the first screen
    return d, recorded(doc)


def test_a_slider_change_patches_the_first_screen_without_a_new_source(dashboard):
    # a change of a fault's amplitude keeps the runs' length: the time series and the regions' lines
    # are patched (no legend of the first screen is rebuilt in the page) and the time axis is not sent
    d, events = dashboard
    d.state.update(fa1=0.42)
    legend_sources = [d.outputs.source, d.inputs.source, d.faults.source, d.inputs.limits,
                      d.regions.contours, d.regions.fault_free, d.regions.start]
    for source in legend_sources:
        assert not any(isinstance(e, ColumnDataChangedEvent) for e in of(events, source)), source.name
    patched = {e.model.name: set(e.patches) for e in events if isinstance(e, ColumnsPatchedEvent)}
    assert {"outputs_source", "inputs_source", "faults_source", "regions_contours"} <= set(patched)
    assert all("t" not in columns for columns in patched.values())
    assert d.faults.source.data["fa1"][-1] == pytest.approx(0.42)
    assert d.outputs.source.data["t"][-1] == pytest.approx(d.state.result.sim.t[-1])


def test_a_longer_run_sends_its_time_axis(dashboard):
    # decimated to as many points as before: patched, its new time axis with it
    d, events = dashboard
    d.state.update(T_end=d.state.scenario.T_end + 2.0)
    [event] = of(events, d.outputs.source)
    assert isinstance(event, ColumnsPatchedEvent) and "t" in event.patches
    assert d.outputs.source.data["t"][-1] == pytest.approx(d.state.result.sim.t[-1], rel=1e-6)


def test_a_run_of_another_length_replaces_the_time_series(dashboard):
    d, events = dashboard
    d.state.update(Ts=0.02)                                         # fewer samples than a plot keeps
    assert [type(e) for e in of(events, d.outputs.source)] == [ColumnDataChangedEvent]
    assert len(d.outputs.source.data["t"]) == len(d.state.result.sim.t)


def test_the_fault_free_contour_is_traced_again_only_when_it_can_move(dashboard, monkeypatch):
    # it depends on the start, the limits and T_f, not on the faults (at the defaults, the T_f contour
    # is bounded by u2: a smaller S2 moves it)
    import app.views.regions as regions

    d, events = dashboard
    traced = []
    trace = regions.level_lines
    monkeypatch.setattr(regions, "level_lines", lambda F1, F2, T_min, levels: traced.append(T_min) or trace(
        F1, F2, T_min, levels))
    d.state.update(fa1=0.42)
    assert not any(T is d.state.result.region.T_min_fault_free for T in traced)
    assert of(events, d.regions.fault_free) == []
    drawn = [list(xs) for xs in d.regions.fault_free.data["xs"]]
    d.state.update(S2=d.state.scenario.S2 - 0.1)
    assert any(T is d.state.result.region.T_min_fault_free for T in traced)
    assert of(events, d.regions.fault_free) != []
    assert [list(xs) for xs in d.regions.fault_free.data["xs"]] != drawn
