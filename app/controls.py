"""The sidebar: presets, replanning, and widgets generated from the scenario's parameters.

Every widget is bound both ways to one parameter of the session's
:class:`ftc_core.Scenario` (``pn.Param``); sliders report on release
(``value_throttled``), so a drag costs one run.
"""
from __future__ import annotations

from decimal import Decimal

import panel as pn
import param

from ftc_core import Scenario

from app.export import run_csv
from app.presets import PRESETS
from app.state import DashboardState
from app.widgets import ReleaseSlider

SECTIONS = {
    "Faults": ["fa1", "ta1", "fa2", "ta2", "loss1", "loss2", "ftc"],
    "Target and transfer time": ["F1_target", "F2_target", "Tf", "Tf_max"],
    "Saturation limits": ["S1", "S2", "eps1", "eps2"],
    "Measurement and estimation": ["T_win", "noise"],
}
ADVANCED = ["K1", "K2", "K3", "Ts", "F1_start", "F2_start", "t_start", "T_end", "seed", "estimator", "family"]


def step_format(step: float) -> str:
    """Slider number format with as many decimals as ``step``: 0.005 -> ``0[.]000``, 1.0 -> ``0``."""
    decimals = max(0, -Decimal(repr(step)).normalize().as_tuple().exponent)
    return "0[.]" + "0" * decimals if decimals else "0"


def widget_specs(names: list[str]) -> dict[str, dict]:
    """``pn.Param`` widget options: throttled sliders for real parameters, an input for integers.

    The labels are the parameters' own (``pn.Param`` shows ``label``).
    """
    specs = {}
    for n in names:
        p = Scenario.param[n]
        if isinstance(p, param.Integer):
            specs[n] = {"type": pn.widgets.IntInput}
        elif isinstance(p, param.Number):
            specs[n] = {"type": ReleaseSlider, "throttled": True, "format": step_format(p.step)}
    return specs


def param_section(state: DashboardState, names: list[str]) -> pn.Param:
    """Widgets for ``names`` of the state's scenario, bound both ways."""
    return pn.Param(state.scenario, parameters=names, widgets=widget_specs(names), show_name=False,
                    sizing_mode="stretch_width", default_layout=pn.Column)


class Controls(pn.viewable.Viewer):
    """Presets, replanning, scenario widgets, CSV download."""

    state = param.ClassSelector(class_=DashboardState)

    def __init__(self, **params):
        super().__init__(**params)
        self.preset_buttons = []
        for key, preset in PRESETS.items():
            b = pn.widgets.Button(label=preset.label, description=preset.description,
                                  color="light", sizing_mode="stretch_width", margin=(2, 3))
            b.on_click(lambda _event, key=key: self.load_preset(key))
            self.preset_buttons.append(b)
        self.note = pn.pane.Markdown("", sizing_mode="stretch_width", margin=(0, 10),
                                     css_classes=["ftc-preset-note"])
        self.replan_button = pn.widgets.Button(label="Apply replanning", color="primary",
                                               sizing_mode="stretch_width",
                                               description="Rerun with the reference adapted to the "
                                                           "classified fault (postponed arrival or new target).")
        self.replan_button.on_click(lambda _event: self.state.apply_replanning())
        self.auto = pn.widgets.Checkbox.from_param(self.state.param.auto_replan,
                                                   label="Replan automatically once classified",
                                                   margin=(8, 10))
        self.download = pn.widgets.FileDownload(callback=lambda: run_csv(self.state.result),
                                                filename="ftc_run.csv", label="Download the run (CSV)",
                                                color="default", sizing_mode="stretch_width")
        sections = [pn.Card(param_section(self.state, names), title=title, collapsible=True,
                            sizing_mode="stretch_width", margin=(4, 2))
                    for title, names in SECTIONS.items()]
        advanced = pn.Card(param_section(self.state, ADVANCED), title="Advanced: gains, sampling, start",
                           collapsed=True, sizing_mode="stretch_width", margin=(4, 2))
        self._layout = pn.Column(
            pn.pane.Markdown("### Presets"), pn.GridBox(*self.preset_buttons, ncols=2, sizing_mode="stretch_width"),
            self.note,
            pn.pane.Markdown("### Replanning"),
            self.replan_button, self.auto,
            *sections, advanced, self.download, sizing_mode="stretch_width")
        self._sync_button()

    def load_preset(self, key: str) -> None:
        """Load preset ``key`` and show what to look at."""
        preset = PRESETS[key]
        self.state.load(preset.values)
        self.note.object = f"**{preset.label}:** {preset.description}"

    @param.depends("state.result", "state.auto_replan", watch=True)
    def _sync_button(self) -> None:
        result = self.state.result
        self.replan_button.disabled = self.state.auto_replan or (result is not None and result.replanned)

    def __panel__(self):
        return self._layout
