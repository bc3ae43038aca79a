"""The page: sidebar controls, status, time series, regions, tolerance map, comparison, estimators."""
from __future__ import annotations

from functools import cached_property

import panel as pn
import param
from bokeh.models import Range1d

from .controls import Controls
from .notebook import keep_in_step
from .query import kept_link, link_text, read_link, values_link
from .ranges import slider_range
from .state import DashboardState
from .style import NARROW_COLUMNS, NARROW_CSS, VIEWPORT, AccessibleBootstrap
from .views.campaign import CampaignView
from .views.estimators import EstimatorsView
from .views.regions import RegionsView
from .views.status import StatusView
from .views.timeseries import ComparisonView, FaultsView, InputsView, OutputsView
from .views.tolerance import ToleranceView
from ftc_core import Scenario

TITLE = "Flatness-based fault-tolerant control"
INTRO = ("A rigid body (2) is steered from a start to a target along the Bézier reference (9) while "
         "actuator faults strike. Algebraic derivative estimation (1) estimates the faults, the "
         "controller (15) compensates them, and the reachable regions tell whether the saturated "
         "inputs still allow the plan: the fault is **accommodable**, **dynamically severe** (arrive "
         "later) or **severe** (choose a new target).")
URL_EXCLUDE = frozenset({"name"})
HEADER = "#0b3d62"
COLUMN_MIN_WIDTH = 300          # below two such columns the views stack (a 1024 px projector keeps two)
SIDEBAR_WIDTH = 320
LINK_DELAY_MS = 300             # the link follows a result shown once the browser has drawn it
TABS_LEFT = ("faults", "compare", "estimators")   # the tabs below the inputs


def theme_switch() -> pn.widgets.Button:
    """A header button that reloads the page in the other theme (``?theme=dark``), URL state kept."""
    dark = pn.config.theme == "dark"
    button = pn.widgets.Button(label="\u2600 Light theme" if dark else "\u263E Dark theme", color="light",
                               width=150, margin=(5, 10), css_classes=["ftc-theme"])
    other = "default" if dark else "dark"
    button.js_on_click(code=f"""
        const url = new URL(window.location.href);
        url.searchParams.set('theme', '{other}');
        window.location.href = url.href;""")
    return button


class Dashboard(pn.viewable.Viewer):
    """All views of one session's :class:`DashboardState`."""

    state = param.ClassSelector(class_=DashboardState)

    def __init__(self, **params):
        if "state" not in params:
            params["state"] = DashboardState()
        super().__init__(**params)
        self.time_range = Range1d(0, self.state.scenario.T_end, name="time_range")
        self.asked = ""                 # the query string the page was opened with (sync_url)
        s = self.state
        self.controls = Controls(state=s)
        self.status = StatusView(state=s)
        self.outputs = OutputsView(state=s, x_range=self.time_range)
        self.inputs = InputsView(state=s, x_range=self.time_range)
        self.regions = RegionsView(state=s)
        # the views off the first screen sit in tabs and are built when their tab is first shown (lighter
        # pages: a student who never opens them costs neither their models nor their updates)
        self.left_tabs = self._tabs("left_tabs", ("Faults", "faults"), ("Replanning comparison", "compare"),
                                    ("Estimator shoot-out", "estimators"))
        self.right_tabs = self._tabs("right_tabs", ("Regions", self.regions), ("Tolerance map", "tolerance"),
                                     ("Campaign", "campaign"))
        self._notebook_layout = None            # built when first shown in a notebook (__panel__)

    def _tabs(self, name: str, *tabs: tuple[str, str | pn.viewable.Viewable]) -> pn.Tabs:
        """Tabs (Panel's ``dynamic``: only the active one is drawn) of ``tabs`` (title, view), a view named by
        its attribute being built when its tab is first active: till then an empty column stands for it,
        which costs a page a seventh of the lazy ``ParamFunction`` it replaces (no inner layout, no watchers)."""
        slots = [pn.Column(sizing_mode="stretch_width", margin=0) if isinstance(view, str) else view
                 for _, view in tabs]
        built = pn.Tabs(*((title, slot) for (title, _), slot in zip(tabs, slots)), dynamic=True,
                        sizing_mode="stretch_width", name=name)

        def fill(index: int) -> None:
            if 0 <= index < len(slots) and isinstance(tabs[index][1], str) and not slots[index].objects:
                slots[index].objects = [getattr(self, tabs[index][1])]

        built.param.watch(lambda event: fill(event.new), "active")   # the drawn column then gets its view
        fill(built.active)
        return built

    @cached_property
    def faults(self) -> FaultsView:
        return FaultsView(state=self.state, x_range=self.time_range)

    @cached_property
    def compare(self) -> ComparisonView:
        return ComparisonView(state=self.state, x_range=self.time_range)

    @cached_property
    def estimators(self) -> EstimatorsView:
        return EstimatorsView(state=self.state)

    @cached_property
    def tolerance(self) -> ToleranceView:
        return ToleranceView(state=self.state)

    @cached_property
    def campaign(self) -> CampaignView:
        return CampaignView(state=self.state)

    def main_area(self) -> pn.Column:
        """Status on top; time series left, regions and tolerance map right, so that the badge,
        the outputs and the regions are in sight together down to a 1024 x 768 projector (the
        columns stack only on narrower windows)."""
        column = {"sizing_mode": "stretch_width", "min_width": COLUMN_MIN_WIDTH, "styles": {"flex": "1 1 0"}}
        left = pn.Column(self.outputs, self.inputs, self.left_tabs, **column)
        right = pn.Column(self.right_tabs, **column)
        return pn.Column(self.status, pn.FlexBox(left, right, flex_wrap="wrap", sizing_mode="stretch_width",
                                                 stylesheets=[NARROW_COLUMNS]), sizing_mode="stretch_width")

    @param.depends("state.result", watch=True)
    def _show_comparison(self) -> None:
        """Once replanning is applied, the comparison (Fig. 7) is what to look at."""
        result = self.state.result
        if result is not None and result.replanned and self.left_tabs.active != TABS_LEFT.index("compare"):
            self.left_tabs.active = TABS_LEFT.index("compare")

    def sidebar(self) -> list:
        """The sidebar's contents: the introduction and the controls."""
        return [pn.pane.Markdown(INTRO), self.controls]

    def template(self, top: pn.viewable.Viewable | None = None) -> pn.template.BootstrapTemplate:
        """The servable page, with a light/dark switch in the header (no external resources), one column
        on a narrow screen (:data:`app.style.NARROW_CSS`); ``top`` heads the sidebar (the lecture's part
        of the page, :mod:`app.lecture.page`)."""
        page = pn.template.BootstrapTemplate(
            title=TITLE, sidebar=[*([top] if top is not None else []), *self.sidebar()], main=[self.main_area()],
            header=[pn.layout.HSpacer(), theme_switch()], sidebar_width=SIDEBAR_WIDTH, header_background=HEADER,
            busy_indicator=None, design=AccessibleBootstrap, meta_viewport=VIEWPORT)
        page.config.raw_css = [*page.config.raw_css, NARROW_CSS]
        return page

    def link_parameters(self) -> dict[str, param.Parameter]:
        """The parameters a link gives, by query name: the scenario's (but its name) and the
        replanning mode."""
        scenario = self.state.scenario
        return {**{k: scenario.param[k] for k in scenario.param if k not in URL_EXCLUDE},
                "auto_replan": self.state.param.auto_replan}

    def read_link(self, search: str) -> tuple[dict, list[str]]:
        """The values of the query string ``search`` and its refusals (:func:`app.query.read_link`),
        a number's range being the one its slider allows now."""
        parameters = self.link_parameters()

        def bounds(name: str) -> tuple[float, float] | None:
            if name != "auto_replan" and isinstance(parameters[name], param.Number):
                return slider_range(self.state.scenario.values(), name, soft=False)
            return None

        return read_link(search, parameters, bounds)

    def link(self, values: dict | None = None) -> str:
        """The query string of the scenario this page computes (or of the scenario ``values``), with
        the page's replanning mode: its values that are not the defaults, what :meth:`go_to` shows."""
        values = {**(values if values is not None else self.state.scenario.values()),
                  "auto_replan": self.state.auto_replan}
        return values_link(values, self.link_parameters())

    def shows_link(self, link: str) -> bool:
        """Whether the page computes the scenario of the query string ``link`` already."""
        values, refused = self.read_link(link)
        auto = values.pop("auto_replan", False)
        return (not refused and auto == self.state.auto_replan
                and {**Scenario.defaults(), **values} == self.state.scenario.values())

    def go_to(self, link: str) -> None:
        """Show the scenario of the query string ``link`` (the defaults but for its values) in one
        run; sliders, plots and the URL follow, as on any change. Its values that do not fit are
        reported in the page, as those of a shared link."""
        values, refused = self.read_link(link)
        auto = values.pop("auto_replan", False)
        if auto != self.state.auto_replan:
            self.state.auto_replan = auto
        self.state.apply_each({**Scenario.defaults(), **values}, refused)

    def sync_url(self) -> None:
        """Mirror the scenario and the replanning mode in the page's URL (shareable link).

        The link's values are read strictly (:func:`app.query.read_link`); those
        that are malformed, repeated or that the scenario rejects are skipped one
        by one and reported in the page, and the URL then shows the values kept.
        The values of each result shown enter the URL :data:`LINK_DELAY_MS` after
        it (a refused value never does).
        """
        location = pn.state.location
        if location is None:
            return
        state, scenario = self.state, self.state.scenario
        parameters = self.link_parameters()
        names = [p for p in parameters if p != "auto_replan"]

        values, refused = self.read_link(location.search)
        if "auto_replan" in values:
            state.auto_replan = values.pop("auto_replan")
        if values or refused:
            state.apply_each(values, refused)

        def text(name: str, value) -> str:
            return link_text(parameters[name], value)

        def shown() -> dict[str, str]:
            """The URL's text of every synced value."""
            return {k: text(k, getattr(state if k == "auto_replan" else scenario, k)) for k in parameters}

        # before the sync, which reads the query as Panel does (leniently) and would apply it again
        asked = self.asked = location.search
        location.search = kept_link(asked, shown())
        location.sync(state, ["auto_replan"])
        doc = pn.state.curdoc

        def restated(event) -> None:
            """The browser reports the address it was opened at (Panel's Location, as the page starts):
            the link shows the values kept again, not the refused ones it was asked with."""
            if event.new == asked and kept_link(asked, shown()) != asked:
                doc.add_next_tick_callback(lambda: setattr(location, "search", kept_link(asked, shown())))

        written = {k: v for k, v in shown().items() if k in names}
        link_due = False

        def write_link() -> None:
            """The values of the result shown that the link does not have yet go into it."""
            nonlocal link_due
            link_due = False
            drawn = state.result.values
            changed = {k: t for k in names if (t := text(k, drawn[k])) != written[k]}
            if changed:
                written.update(changed)
                location.update_query(**changed)

        def published(_event) -> None:
            """A result is shown: the link follows it LINK_DELAY_MS later, once the browser has drawn
            it (sent with it, or before it, the browser's new address and its answer came first)."""
            nonlocal link_due
            if not link_due:
                link_due = True
                doc.add_timeout_callback(write_link, LINK_DELAY_MS)

        if doc is not None:
            location.param.watch(restated, "search")
            state.param.watch(published, "result")

    def __panel__(self) -> pn.Row:
        """The whole dashboard in one layout, as a notebook shows it: the sidebar's controls left of
        the main area (a served page is :meth:`template`). Built once; shown in a notebook, each
        publication's in-place changes of the views are sent to it (:func:`app.notebook.keep_in_step`)."""
        if self._notebook_layout is None:
            self._notebook_layout = pn.Row(pn.Column(*self.sidebar(), width=SIDEBAR_WIDTH), self.main_area(),
                                           sizing_mode="stretch_width", name="notebook_dashboard")
            keep_in_step(self.state, self._notebook_layout)
        return self._notebook_layout
