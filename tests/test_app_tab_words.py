"""The tabs' plots in words and shapes (issue 33): the fault-tolerance map, the campaign's map and
matrix, the estimator shoot-out, each said from the data it draws, on awkward cases (one class only,
a sliver, a point off the map, no margin, a cancelled campaign, a tie, a quantity not measured); the
campaign's legend names what its map draws, no more."""
from __future__ import annotations

import re
from types import SimpleNamespace

import holoviews as hv
import numpy as np
import pandas as pd
import param
import pytest
from bokeh.models import ColumnDataSource, GlyphRenderer
from test_campaign import synthetic

import ftc_core
from app.described import campaign_description, estimators_description, map_cell, share_words, tolerance_description
from app.state import DashboardState
from app.style import CLASS_MARKERS, CLASS_NAMES, MARKER_SYMBOLS
from app.views.campaign import (CATEGORIES, COLOR_BY, MARKERS, CampaignView, cell_shapes, crossed, crossed_cells,
                                label, legend_html)
from app.views.tolerance import tolerance_labels, tolerance_shapes
from ftc_core.tolerance import FaultToleranceMap, FaultToleranceMargins


def tolerance_result(classes, *, fa=(0.0, 0.0), estimate=(0.0, 0.0), accommodable=((-0.5, 0.5), (-0.3, 0.2))):
    """A result whose map has the class codes ``classes`` (rows F_a,2, columns F_a,1, both over [-1, 1])."""
    classes = np.asarray(classes, dtype=np.int8)
    tmap = FaultToleranceMap(Fa1=np.linspace(-1, 1, classes.shape[1]), Fa2=np.linspace(-1, 1, classes.shape[0]),
                             T_min=np.zeros(classes.shape), classes=classes)
    margins = FaultToleranceMargins(accommodable=np.array(accommodable, dtype=float), reachable=np.zeros((2, 2)))
    return SimpleNamespace(tolerance=tmap, margins=margins, values={"fa1": fa[0], "fa2": fa[1]},
                           classification=SimpleNamespace(Fa_hat=np.array(estimate, dtype=float)))


def said_shares(text: str) -> dict[str, str]:
    return dict((m.group(1), m.group(2)) for m in re.finditer(
        r"(accommodable|dynamically severe|severe) ((?:under|over) \d+ %|\d+ %)", text))


def test_the_maps_shares_are_its_cells_and_a_sliver_is_never_none():
    classes = np.zeros((100, 100), dtype=np.int8)
    classes[:, 60:] = 2                                  # 40 % severe
    classes[0, 0] = 1                                    # one cell in 10 000: a sliver, not "0 %"
    text = tolerance_description(tolerance_result(classes))
    assert said_shares(text) == {"accommodable": "60 %", "dynamically severe": "under 1 %", "severe": "40 %"}
    assert share_words(9999, 10000) == "over 99 %" and share_words(0, 5) == "0 %" and share_words(5, 5) == "100 %"


def test_a_map_of_one_class_and_absent_classes_are_said_so():
    assert "all of it severe." in tolerance_description(tolerance_result(np.full((5, 5), 2)))
    text = tolerance_description(tolerance_result(np.array([[0, 0], [2, 2]])))
    assert "accommodable 50 %, severe 50 % (no dynamically severe fault)" in text


def test_the_points_are_placed_in_the_class_of_their_cell_or_off_the_map():
    classes = np.array([[0, 1, 2], [0, 1, 2], [0, 1, 2]])            # columns: F_a,1 = -1, 0, +1
    r = tolerance_result(classes, fa=(0.9, -0.2), estimate=(0.1, 0.0))
    text = tolerance_description(r)
    assert "The injected fault (+0.90, -0.20) lies in the severe part" in text
    assert "its estimate (+0.10, +0.00) lies in the dynamically severe part" in text
    off = tolerance_description(tolerance_result(classes, fa=(1.6, 0.0), estimate=(np.nan, np.nan)))
    assert "The injected fault (+1.60, +0.00) lies outside the map" in off and "its estimate: none" in off
    assert map_cell(r.tolerance, 1.49, 0.0) == (1, 2) and map_cell(r.tolerance, 1.51, 0.0) is None
    hidden = tolerance_description(r, hidden="class")
    assert "severe part" not in hidden and "vote first" in hidden


def test_the_margins_are_said_as_the_table_shows_them_and_none_when_nan():
    text = tolerance_description(tolerance_result(np.zeros((3, 3)), accommodable=((-0.61, 0.95), (np.nan, np.nan))))
    assert "accommodable for F_a,1 in [-0.61, +0.95] and no F_a,2 (the other actuator healthy)" in text


def test_the_served_map_in_words_matches_its_data():
    result = DashboardState().result
    tmap = result.tolerance
    text = tolerance_description(result)
    counts = np.bincount(np.asarray(tmap.classes).ravel(), minlength=3)
    for name, share in said_shares(text).items():
        n = counts[CLASS_NAMES.index(name)]
        assert share == share_words(int(n), tmap.classes.size) and n > 0, name
    cell = map_cell(tmap, result.values["fa1"], result.values["fa2"])
    assert f"lies in the {CLASS_NAMES[int(tmap.classes[cell])]} part" in text


def test_every_class_on_the_map_has_its_word_and_its_shapes_their_class():
    classes = np.zeros((60, 80), dtype=np.int8)
    classes[40:, :] = 2
    classes[10, 70] = 1                                     # a sliver between the 9 x 9 shapes
    tmap = tolerance_result(classes).tolerance
    words = tolerance_labels(tmap)
    assert sorted(words["text"]) == sorted(CLASS_NAMES)
    for x, y, name in zip(words["x"], words["y"], words["text"]):
        assert CLASS_NAMES[int(tmap.classes[map_cell(tmap, x, y)])] == name
    assert tolerance_labels(tolerance_result(np.zeros((4, 4))).tolerance)["text"] == [CLASS_NAMES[0]]
    shapes = tolerance_shapes(tmap)
    for x, y, marker, name in zip(shapes["x"], shapes["y"], shapes["marker"], shapes["class_name"]):
        assert name == CLASS_NAMES[int(tmap.classes[map_cell(tmap, x, y)])] and marker == CLASS_MARKERS[name]


# -- the campaign -----------------------------------------------------------------------------------------------

VARY = {"fa1": [0.0, 0.2, 0.4], "fa2": [0.0, 0.3]}
# cases in design order (fa1 outer, fa2 inner): (0, 0), (0, .3), (.2, 0), (.2, .3), (.4, 0), (.4, .3)
OFFLINE = [0, 0, 0, 2, 1, 2]                 # accommodable, ..., severe
ONLINE = [1, 3, 1, 3, 3, 3]                  # accommodable, severe, accommodable, severe, severe, severe
VERDICT = [0, 1, 0, 2, 2, 2]


def campaign():
    return synthetic({"offline_class": OFFLINE, "fault_class": ONLINE, "verdict": VERDICT}, VARY)


def labels(result):
    return {k: label(k) for k in result.varied}


def test_the_campaign_in_words_counts_its_cells_crosses_and_runs():
    r = campaign()
    text = campaign_description(r, "verdict", "verdict", labels(r), crosses=False)
    assert "6 cells of 1 seed each, 6 of 6 cases run" in text
    assert "tracked in 2 cells, saturated in 1 cell, failed in 3 cells" in text and "Crossed" not in text
    online = campaign_description(r, "fault_class", "online class", labels(r), crosses=True)
    assert "accommodable in 2 cells, severe in 4 cells" in online and "no fault in" not in online
    # (0, .3): severe online, accommodable offline; (.4, 0): severe against dynamically severe
    assert "Crossed, the online class differing from the static one: 2 cells: " in online
    assert f"({label('fa1')} = 0, {label('fa2')} = 0.3)" in online and f"({label('fa1')} = 0.4, {label('fa2')} = 0)" in online
    table = r.confusion("offline_class")
    assert f"accommodable {table.loc['accommodable', 'tracked']} tracked, 1 saturated, 0 failed" in text
    assert "dynamically severe 0 tracked, 0 saturated, 1 failed; severe 0 tracked, 0 saturated, 2 failed" in text


def test_a_cancelled_campaign_says_its_empty_cells_and_none_says_so():
    r = campaign()
    part = type(r)(r.table.iloc[:4], r.design, r.base, True, 1.0)
    text = campaign_description(part, "verdict", "verdict", labels(part), crosses=False)
    assert "4 of 6 cases run" in text and "; 2 cells without a case" in text
    assert campaign_description(None, "verdict", "verdict", {}, crosses=False).startswith("No campaign yet")


def rendered(view: CampaignView) -> dict[str, dict]:
    fig = hv.render(view._map_element())
    return {m.name: (m, [g for g in fig.select({"type": GlyphRenderer}) if g.data_source is m])
            for m in fig.select({"type": ColumnDataSource}) if m.name}


@pytest.mark.parametrize("shown", list(COLOR_BY))
def test_the_campaign_legend_names_what_the_map_draws(shown):
    view = CampaignView(state=DashboardState())
    with param.edit_constant(view):
        view.result = campaign()
    view.color_by = shown
    column = COLOR_BY[shown]
    drawn = rendered(view)
    crosses, _ = drawn["campaign_crosses"]
    legend = view.legend.object
    assert ("ftc-campaign-crosses" in legend) == (len(crosses.data["fa1"]) > 0) == (column != "verdict")
    keys = dict(re.findall(r'data-category="([^"]+)" data-marker="([^"]+)"', legend))
    assert list(keys) == list(CATEGORIES[column])
    cells = view.result.map(column, "fa1", "fa2")
    shaped = 0
    for name, (source, (renderer,)) in drawn.items():
        if not name.startswith("campaign_shapes_") or not len(source.data["fa1"]):
            continue
        marker = renderer.glyph.marker
        for x, y in zip(source.data["fa1"], source.data["fa2"]):
            category = cells.names()[list(cells.y_values).index(y), list(cells.x_values).index(x)]
            assert name == f"campaign_shapes_{category.replace(' ', '_')}"
            assert keys[category] == marker == MARKERS[category]
            assert f"{MARKER_SYMBOLS[marker]} {category}" in legend
            shaped += 1
    assert shaped == 6 == sum(len(p) for p in cell_shapes(view.result, column).values())   # every cell with a case
    assert "In words." in view.description.object and shown in view.description.object


def test_a_class_map_without_disagreement_names_no_crosses():
    view = CampaignView(state=DashboardState())
    agree = synthetic({"offline_class": OFFLINE, "fault_class": [c + 1 for c in OFFLINE], "verdict": VERDICT}, VARY)
    with param.edit_constant(view):
        view.result = agree
    view.color_by = "offline class"
    assert len(crossed_cells(agree, "offline_class")) == 0 and crossed("offline_class")
    assert "ftc-campaign-crosses" not in view.legend.object
    assert len(rendered(view)["campaign_crosses"][0].data["fa1"]) == 0
    assert "Crossed, the online class differing from the static one: 0 cells." in view.description.object


def test_the_campaign_legend_without_crosses_has_every_key():
    text = legend_html(CATEGORIES["fault_class"], crosses=False)
    assert all(f'data-category="{c}"' in text for c in CATEGORIES["fault_class"]) and "✕" not in text


# -- the estimator shoot-out ------------------------------------------------------------------------------------

def shoot_out(rows: dict[str, dict]) -> pd.DataFrame:
    columns = ("delay", "settling", "overshoot", "steady_error", "verdict")
    return pd.DataFrame([{c: row[c] for c in columns} for row in rows.values()],
                        index=pd.Index(list(rows), name="estimator"))


def test_the_shoot_out_in_words_says_each_estimators_numbers_and_the_best():
    nan = float("nan")
    table = shoot_out({"kernel": dict(delay=0.051, settling=0.092, overshoot=0.0, steady_error=0.0045, verdict="tracked"),
                       "literal": dict(delay=nan, settling=nan, overshoot=5.4, steady_error=0.2477, verdict="failed"),
                       "jacobi1": dict(delay=0.030, settling=0.092, overshoot=0.081, steady_error=0.0061,
                                       verdict="saturated"),
                       "ekf": dict(delay=0.050, settling=0.208, overshoot=nan, steady_error=0.0017, verdict="tracked")})
    text = estimators_description(table)
    assert ("kernel: the estimate settles 92 ms after a step (delay 51 ms, overshoot 0.0 %), tracking error "
            "0.0045 at the end, tracked") in text
    assert "literal: the estimate never settles after a step, tracking error 0.25 at the end, failed" in text
    assert "(delay 50 ms, overshoot not measured)" in text
    assert "Shortest settling: kernel and jacobi1 (92 ms); smallest steady error: ekf (0.0017)." in text   # a tie
    alone = estimators_description(table.iloc[:1])
    assert "Shortest" not in alone and alone.count(":") == 2


def test_the_shoot_out_words_follow_the_real_table():
    state = DashboardState()
    runs = ftc_core.compare.estimator_runs(state.scenario.copy(), ["kernel", "ekf"], repeats=0)
    table = ftc_core.compare.comparison_table(runs)
    text = estimators_description(table)
    for name, row in table.iterrows():
        assert f"{name}: the estimate settles {row['settling'] * 1e3:.0f} ms" in text
        assert f"tracking error {row['steady_error']:.2g} at the end, {row['verdict']}" in text


def test_the_tabs_show_their_words_below_their_plots():
    from app.views.estimators import EstimatorsView
    from app.views.tolerance import ToleranceView
    from app.widgets import in_words

    state = DashboardState()
    tolerance = ToleranceView(state=state)
    assert tolerance.description.object == in_words(tolerance_description(state.result))
    present = {CLASS_NAMES[int(k)] for k in np.unique(state.result.tolerance.classes)}
    assert sorted(tolerance.words.data["text"]) == sorted(present)
    estimators = EstimatorsView(state=state)
    assert not estimators.description.visible                            # nothing compared yet
    estimators.choice.value = ["kernel"]
    estimators.compare()
    assert estimators.description.visible and "kernel: the estimate settles" in estimators.description.object
