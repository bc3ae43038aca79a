"""The sidebar's widgets come from the scenario's parameters: their labels, the slider formats from the steps."""
from __future__ import annotations

import panel as pn
import pytest

from app.controls import ADVANCED, SECTIONS, Controls, step_format
from app.state import DashboardState
from app.widgets import ReleaseSlider
from ftc_core import Scenario


@pytest.mark.parametrize("step, fmt", [(1.0, "0"), (0.5, "0[.]0"), (0.1, "0[.]0"), (0.05, "0[.]00"),
                                       (0.01, "0[.]00"), (0.005, "0[.]000"), (0.001, "0[.]000"), (1e-4, "0[.]0000")])
def test_slider_format_has_the_decimals_of_the_step(step, fmt):
    assert step_format(step) == fmt


def test_every_widget_shows_its_parameters_label():
    controls = Controls(state=DashboardState())
    widgets = {w.label: w for w in controls.__panel__().select(pn.widgets.Widget)}
    for name in [n for names in SECTIONS.values() for n in names] + ADVANCED:
        p = Scenario.param[name]
        widget = widgets[p.label]
        assert widget.value == getattr(controls.state.scenario, name)
        if isinstance(widget, ReleaseSlider):
            assert widget.format == step_format(p.step)
    assert isinstance(widgets[Scenario.param["seed"].label], pn.widgets.IntInput)
