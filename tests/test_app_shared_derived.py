"""app.shared.Derived and its use by the views: what a view derives from a shared result is computed
once for every page that shows it, bounded, read-only, and each page draws the same as alone."""
from __future__ import annotations

import gc
import weakref

import numpy as np
import pytest

from app.dashboard import Dashboard
from app.downsample import minmax_decimate
import app.views.regions as regions_module
import app.views.timeseries as timeseries
from app.shared import Derived
from app.state import DashboardState
from app.views.regions import RegionsView, level_labels, level_lines
from app.views.timeseries import InputsView, OutputsView

SEVERE = {"fa2": 0.3, "ta2": 3.0, "fa1": 0.1, "ta1": 12.0}


class Owner:
    """An object a value is derived from (weakly referable, as a run or a region map)."""


def test_one_computation_per_owner_and_name():
    derived, calls = Derived(8), []
    a, b = Owner(), Owner()

    def value(tag):
        calls.append(tag)
        return {"x": np.arange(3.0), "pieces": [np.zeros(2)]}

    first = derived.get(a, "lines", lambda: value("a"))
    assert derived.get(a, "lines", lambda: value("again")) is first        # the same object, not computed
    assert derived.get(b, "lines", lambda: value("b")) is not first        # another owner
    derived.get(a, ("labels", 1.0), lambda: value("labels"))               # another name
    assert calls == ["a", "b", "labels"] and derived.computed == 3
    assert not first["x"].flags.writeable and not first["pieces"][0].flags.writeable   # shared: read-only
    with pytest.raises(ValueError):
        first["x"][0] = 1.0


def test_it_keeps_the_latest_entries_only_and_no_owner_alive():
    derived = Derived(2)
    owners = [Owner() for _ in range(3)]
    for k, o in enumerate(owners):
        derived.get(o, "v", lambda k=k: k)
    assert len(derived) == 2
    assert derived.get(owners[0], "v", lambda: "again") == "again"        # the oldest was dropped
    assert derived.get(owners[2], "v", lambda: "again") == 2              # the newest was kept
    gone = weakref.ref(owners[1])
    del owners[1]
    gc.collect()
    assert gone() is None                                                   # an entry keeps no run alive
    with pytest.raises(ValueError, match="max_entries must be at least 1, not 0"):
        Derived(0)


def test_an_entry_whose_owner_died_is_not_taken_for_a_new_owner_at_the_same_id(monkeypatch):
    derived = Derived(4)
    old = Owner()
    derived.get(old, "v", lambda: "old")
    ident = id(old)
    del old
    gc.collect()
    new = Owner()
    monkeypatch.setattr("app.shared.id", lambda obj: ident if obj is new else id(obj), raising=False)
    assert derived.get(new, "v", lambda: "new") == "new"


def counted(monkeypatch, module, name: str) -> list:
    """The arguments of each call of ``module.name`` from here on (it still computes)."""
    calls, real = [], getattr(module, name)

    def counting(*args, **kwargs):
        calls.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, counting)
    return calls


@pytest.fixture(scope="module")
def state():
    s = DashboardState()
    assert s.update(**SEVERE), s.message
    assert s.result.complete
    return s


def test_two_pages_of_one_result_draw_the_same_series_computed_once(state, monkeypatch):
    board = Dashboard(state=state)
    decimated = counted(monkeypatch, timeseries, "minmax_decimate")
    first = OutputsView(state=state, x_range=board.time_range)
    second = OutputsView(state=state, x_range=board.time_range)
    assert len(decimated) <= 1                                             # the second page computed nothing
    sim = state.result.sim
    t, cols = minmax_decimate(sim.t, {"F1": sim.x[:, 0], "F2": sim.x[:, 2]})   # what a page drew alone
    for view in (first, second):
        assert np.array_equal(view.source.data["t"], t.astype(np.float32))
        assert np.array_equal(view.source.data["F1"], cols["F1"].astype(np.float32))
        assert np.array_equal(view.source.data["F2"], cols["F2"].astype(np.float32))
    for k in first.source.data:                                            # each page's own, writable columns
        assert first.source.data[k] is not second.source.data[k] and first.source.data[k].flags.writeable
    inputs = InputsView(state=state, x_range=board.time_range)
    assert set(inputs.source.data) != set(first.source.data)               # another view: its own series


def test_two_pages_of_one_region_map_draw_the_same_lines_and_labels_computed_once(state, monkeypatch):
    lines_made = counted(monkeypatch, regions_module, "level_lines")
    labels_made = counted(monkeypatch, regions_module, "level_labels")
    first = RegionsView(state=state)
    second = RegionsView(state=state)
    region, v = state.result.region, state.result.values
    mapped = [a for a in lines_made if a[2] is region.T_min]              # not the fault-free line (its own)
    assert len(mapped) <= 1 and len(labels_made) <= 1                      # the second page computed nothing
    lines = level_lines(region.F1, region.F2, region.T_min, region.levels)   # what a page drew alone
    assert first.contours.data == second.contours.data == lines
    labels = first.level_text.data
    assert labels == second.level_text.data and len(labels["text"]) == len(region.levels)
    target = (v["F1_target"], v["F2_target"])
    span = (region.F1[-1] - region.F1[0], region.F2[-1] - region.F2[0])
    above = (target[0], target[1] + (-0.1 if target[1] > region.F2[0] + 0.85 * span[1] else 0.1) * span[1])
    assert labels == level_labels(lines, [(v["F1_start"], v["F2_start"]), target, above],
                                  (region.F1[0], region.F2[0]), span)
    assert first.contours.data["xs"] is not second.contours.data["xs"]     # each page's own lists
