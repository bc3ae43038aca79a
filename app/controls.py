"""The sidebar: presets, replanning, and one widget per scenario parameter.

Each widget is built from its parameter of :class:`ftc_core.Scenario` (label,
doc, bounds, step). A change made in a widget goes through
:meth:`DashboardState.update`, which checks it and runs it, or refuses it and
says why; the widgets always show the scenario's values, and the sliders'
ranges follow the other parameters (``T_f <= T_end - t_start``,
``T_f <= T_f,max``, ``T_win >= 2 Ts``, ``eps < S``, ...), so that every slider
position is a valid value. Sliders act on release (``value_throttled``), so a
drag costs one run.
"""
from __future__ import annotations

import panel as pn
import param

from .export import run_csv
from .presets import PRESETS
from .ranges import decimals_of, on_step, slider_range
from .rules import PAGE_RULES
from .state import DashboardState
from .widgets import Markdown, ReleaseSlider, WholeNumberInput
from ftc_core import Scenario
from ftc_core.scenario import Registered

SECTIONS = {
    "Faults": ["fa1", "ta1", "fa2", "ta2", "loss1", "loss2", "ftc"],
    "Target and transfer time": ["F1_target", "F2_target", "Tf", "Tf_max"],
    "Saturation limits": ["S1", "S2", "eps1", "eps2"],
    "Measurement and estimation": ["T_win", "noise"],
}
ADVANCED = ["K1", "K2", "K3", "Ts", "F1_start", "F2_start", "t_start", "T_end", "seed", "estimator", "family"]


def step_format(step: float, value: float | None = None) -> str:
    """Slider number format with as many decimals as ``step`` (and as the ``value`` shown, should it lie
    off the step's grid, as K3 = 2.25 on a 0.1 grid): 0.005 -> ``0[.]000``, 1.0 -> ``0``."""
    decimals = max(decimals_of(step), decimals_of(value) if value is not None else 0)
    return "0[.]" + "0" * decimals if decimals else "0"


def toggle_label(label: str, on: bool) -> str:
    """A toggle's text says its state, so its accessible name does too."""
    return f"{label}: {'on' if on else 'off'}"


def make_widget(name: str, values: dict) -> pn.widgets.Widget:
    """The widget of scenario parameter ``name``, from the parameter's label, doc, range and step,
    showing its value in ``values`` (all the scenario's values: they set the slider's range)."""
    p, value = Scenario.param[name], values[name]
    if isinstance(p, param.Boolean):                 # a toggle: its text, with the state, is its accessible name
        cls, kw = pn.widgets.Toggle, {"label": toggle_label(p.label, value), "color": "light"}
    elif isinstance(p, Registered):                  # the registry's names now, an entry added later too
        cls, kw = pn.widgets.Select, {"label": p.label, "options": p.choices()}
    elif isinstance(p, param.Integer):                # its range is checked where it enters the scenario
        cls, kw = WholeNumberInput, {"label": p.label, "step": 1}
    else:
        start, end = slider_range(values, name)
        cls, kw = ReleaseSlider, {"label": p.label, "start": start, "end": end, "step": p.step,
                                  "format": step_format(p.step, value)}
    if "description" in cls.param:                   # the parameter's doc as the widget's tooltip
        kw["description"] = p.help() if isinstance(p, Registered) else p.doc
    return cls(value=value, sizing_mode="stretch_width", margin=(2, 10), **kw)


def shows(slider: ReleaseSlider, value: float) -> bool:
    """Whether ``slider`` already shows ``value``: its value is ``value`` up to the binary noise of
    the browser's ``start + k step`` (``0.30000000000000004`` for ``0.3``), nothing a user could see."""
    return abs(slider.value - value) <= 1e-9 * slider.step


class ScenarioWidgets:
    """The widgets of the scenario parameters ``names``, kept in step with the state.

    Attributes
    ----------
    widgets : dict
        Parameter name to widget.
    """

    def __init__(self, state: DashboardState, names: list[str]):
        self.state = state
        self._syncing = False
        values = state.scenario.values()
        self.widgets = {n: make_widget(n, values) for n in names}
        for n, w in self.widgets.items():
            event = "value_throttled" if isinstance(w, ReleaseSlider) else "value"
            w.param.watch(lambda e, n=n: self._changed(n, e.new), event)
        state.scenario.param.watch(lambda *_e: self.sync(), list(names) + [p for p in _RANGE_DEPENDS if p not in names])
        state.param.watch(lambda *_e: self.sync(), "rejected")
        self.sync()

    def _changed(self, name: str, value) -> None:
        """A widget's value enters the scenario here (a slider's on its step's decimals)."""
        if self._syncing:
            return
        if isinstance(self.widgets[name], ReleaseSlider):
            value = on_step(value, self.widgets[name].step)
        elif isinstance(value, float) and value.is_integer() and isinstance(Scenario.param[name], param.Integer):
            value = int(value)          # a whole number typed in a box; other numbers are refused with the range
        if value != getattr(self.state.scenario, name):
            self.state.update(**{name: value})
        else:                           # the slider shows the scenario's value, not the browser's float
            self.sync()

    def sync(self) -> None:
        """Show the scenario's values, and the ranges they leave each slider."""
        values = self.state.scenario.values()
        self._syncing = True
        try:
            for n, w in self.widgets.items():
                updates = {"value": values[n]}
                if isinstance(w, ReleaseSlider):
                    updates["start"], updates["end"] = slider_range(values, n)
                    updates["value_throttled"] = values[n]
                    if shows(w, values[n]):     # the browser's own float of that step: no echo
                        del updates["value"], updates["value_throttled"]
                elif isinstance(w, pn.widgets.Toggle):
                    updates["label"] = toggle_label(Scenario.param[n].label, values[n])
                updates = {k: v for k, v in updates.items() if getattr(w, k) != v}   # mostly none: checked once
                if updates:
                    with param.edit_constant(w):
                        w.param.update(**updates)
        finally:
            self._syncing = False

    def column(self) -> pn.Column:
        """The widgets, one below the other."""
        return pn.Column(*self.widgets.values(), sizing_mode="stretch_width")


# every parameter another slider's range depends on (see app.ranges.slider_range)
_RANGE_DEPENDS = Scenario.range_dependencies(rules=PAGE_RULES)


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
        self.note = Markdown("", sizing_mode="stretch_width", margin=(0, 10), css_classes=["ftc-preset-note"])
        self._preset = None
        self.replan_button = pn.widgets.Button(label="Apply replanning", color="primary",
                                               sizing_mode="stretch_width",
                                               description="Rerun with the reference adapted to the "
                                                           "classified fault (postponed arrival or new target).")
        self.replan_button.on_click(lambda _event: self.state.apply_replanning())
        auto = self.state.param.auto_replan
        self.auto = pn.widgets.Toggle(label=toggle_label(auto.label, self.state.auto_replan),
                                      value=self.state.auto_replan, color="light",
                                      sizing_mode="stretch_width", margin=(6, 10))
        self.auto.param.watch(lambda e: setattr(self.state, "auto_replan", e.new), "value")
        self.download = pn.widgets.FileDownload(callback=lambda: run_csv(self.state.result),
                                                filename="ftc_run.csv", label="Download the run (CSV)",
                                                color="default", sizing_mode="stretch_width")
        self.sections = {title: ScenarioWidgets(self.state, names) for title, names in SECTIONS.items()}
        self.sections["Advanced: gains, sampling, start"] = ScenarioWidgets(self.state, ADVANCED)
        cards = [pn.Card(w.column(), title=title, collapsed=title.startswith("Advanced"),
                         sizing_mode="stretch_width", margin=(4, 2)) for title, w in self.sections.items()]
        self._layout = pn.Column(
            pn.pane.Markdown("### Presets"), pn.GridBox(*self.preset_buttons, ncols=2, sizing_mode="stretch_width"),
            self.note,
            pn.pane.Markdown("### Replanning"),
            self.replan_button, self.auto,
            *cards, self.download, sizing_mode="stretch_width")
        self._sync_buttons()

    @property
    def widgets(self) -> dict[str, pn.widgets.Widget]:
        """Every scenario widget by parameter name."""
        return {n: w for section in self.sections.values() for n, w in section.widgets.items()}

    def load_preset(self, key: str) -> None:
        """Load preset ``key`` and show what to look at (until the scenario leaves the preset)."""
        preset = PRESETS[key]
        if self.state.load(preset.values):
            self._preset = preset
            self.note.object = f"**{preset.label}:** {preset.description}"

    @param.depends("state.result", "state.auto_replan", watch=True)
    def _sync_buttons(self) -> None:
        result = self.state.result
        self.replan_button.disabled = self.state.auto_replan or (result is not None and result.replanned)
        self.auto.param.update(value=self.state.auto_replan,
                               label=toggle_label(self.state.param.auto_replan.label, self.state.auto_replan))
        if self._preset is not None and result is not None and not self._on_preset(result.values):
            self._preset, self.note.object = None, ""

    def _on_preset(self, values: dict) -> bool:
        """Whether ``values`` are still those of the loaded preset (replanning aside)."""
        want = {**Scenario.defaults(), **self._preset.values}
        return all(values[k] == v for k, v in want.items() if k != "replan")

    def __panel__(self):
        return self._layout
