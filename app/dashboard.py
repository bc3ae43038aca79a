"""The page: sidebar controls, status, time series, regions, tolerance map, comparison, estimators."""
from __future__ import annotations

from functools import cached_property

import panel as pn
import param
from bokeh.models import Range1d

from .controls import Controls, toggle_label
from .copylink import CopyLink
from .history import PageHistory
from .notebook import keep_in_step
from .present import PRESENT_COLUMNS, PRESENT_CSS, PageClass, Scaled, figures_of
from .query import link_text, read_link, updated_link, values_link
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
LATER = ("faults", "compare", "estimators", "tolerance", "campaign")   # the views built when first shown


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
    present = param.Boolean(False, label="Presentation mode",
                            doc="Larger type and thicker lines for the back row (the link's ``present=true``).")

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
        # for the back row and the lecturer: presentation mode, pin this run, copy link, back and forward
        self.scaled = Scaled()
        self.page_class = PageClass(present=self.present)
        self.present_switch = pn.widgets.Toggle(label=toggle_label(self.param.present.label, self.present),
                                                value=self.present, color="light", width=210, margin=(5, 10),
                                                css_classes=["ftc-present-switch"])
        self.present_switch.param.watch(lambda e: setattr(self, "present", e.new), "value")
        self.pin_button = pn.widgets.Button(label="Pin this run", color="light", sizing_mode="stretch_width",
                                            margin=(2, 3), description="Keep this run's outputs and inputs drawn, "
                                            "dashed, beside the next runs (before and after on one plot).")
        self.pin_button.on_click(lambda _event: self.state.pin())
        self.unpin_button = pn.widgets.Button(label="Unpin", color="light", sizing_mode="stretch_width",
                                              margin=(2, 3), disabled=True,
                                              description="Draw the pinned run no more.")
        self.unpin_button.on_click(lambda _event: self.state.unpin())
        self.copy_link = CopyLink(link=self.link(), sizing_mode="stretch_width", margin=(2, 3))
        self.history: PageHistory | None = None  # the page's history entries (a served page: sync_url)
        self.follows_lecture = False             # a student's page following the lecture (app/lecture/page.py)
        self._here = ""                          # the query of the history entry the browser shows
        self._navigated: dict | None = None      # the scenario that back or forward went to, until written
        self._entry_followed = True              # the entry shown is the lecture's (or the page's first)
        s.param.watch(self._pinned, "pinned", precedence=1)    # after the views have drawn the pin
        s.param.watch(self._result_link, "result")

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
                slots[index].objects = [self._built(tabs[index][1])]

        built.param.watch(lambda event: fill(event.new), "active")   # the drawn column then gets its view
        fill(built.active)
        return built

    def _built(self, name: str) -> pn.viewable.Viewer:
        """The view ``name``, its plots at the presentation size if the mode is on."""
        view = getattr(self, name)
        if self.present:
            self.scaled.show(figures_of(view), True)
        return view

    def views(self) -> list[pn.viewable.Viewer]:
        """The views built so far (those of the tabs not yet shown are not)."""
        return [self.status, self.outputs, self.inputs, self.regions, *(self.__dict__[n] for n in LATER
                                                                       if n in self.__dict__)]

    @param.depends("present", watch=True)
    def _present(self) -> None:
        """Presentation mode on or off: the page's text, every plot built, the switch and the link."""
        self.page_class.present = self.present
        self.scaled.show([f for view in self.views() for f in figures_of(view)], self.present)
        self.present_switch.param.update(value=self.present,
                                         label=toggle_label(self.param.present.label, self.present))
        if self.history is not None:
            self._write_link(self.state.result.values if self.state.result is not None else None)

    def _pinned(self, _event) -> None:
        """A run pinned or unpinned: its curves at the presentation size; *Unpin* only with one pinned."""
        if self.present:
            self.scaled.show([self.outputs.figure, self.inputs.figure], True)
        self.unpin_button.disabled = self.state.pinned is None

    def _result_link(self, _event) -> None:
        """*Copy link* copies the scenario of the result shown."""
        self.copy_link.link = self.link(self.state.result.values)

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
                                                 stylesheets=[PRESENT_COLUMNS, NARROW_COLUMNS]),
                         sizing_mode="stretch_width")

    @param.depends("state.result", watch=True)
    def _show_comparison(self) -> None:
        """Once replanning is applied, the comparison (Fig. 7) is what to look at."""
        result = self.state.result
        if result is not None and result.replanned and self.left_tabs.active != TABS_LEFT.index("compare"):
            self.left_tabs.active = TABS_LEFT.index("compare")

    def sidebar(self, served: bool = False) -> list:
        """The sidebar's contents: the introduction, *Pin this run* (and on a ``served`` page *Copy link*)
        and the controls."""
        tools = [self.pin_button, self.unpin_button, *([self.copy_link] if served else [])]
        return [pn.pane.Markdown(INTRO), pn.GridBox(*tools, ncols=2, sizing_mode="stretch_width"), self.controls]

    def template(self, top: pn.viewable.Viewable | None = None) -> pn.template.BootstrapTemplate:
        """The servable page, with a light/dark switch in the header (no external resources), one column
        on a narrow screen (:data:`app.style.NARROW_CSS`); ``top`` heads the sidebar (the lecture's part
        of the page, :mod:`app.lecture.page`)."""
        page = pn.template.BootstrapTemplate(
            title=TITLE, sidebar=[*([top] if top is not None else []), *self.sidebar(served=True)],
            main=[self.main_area()],
            header=[pn.layout.HSpacer(), self.present_switch, theme_switch(), self.page_class,
                    *([self.history] if self.history is not None else [])],
            sidebar_width=SIDEBAR_WIDTH, header_background=HEADER, busy_indicator=None, design=AccessibleBootstrap,
            meta_viewport=VIEWPORT)
        page.config.raw_css = [*page.config.raw_css, NARROW_CSS, PRESENT_CSS]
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
        # only the values that change are checked and set (a follower's slider release is one of ~30);
        # ``replan`` always, as DashboardState.update would otherwise take the replanning mode's
        shown = self.state.scenario.values()
        with self.state.at_once_if_shared():             # a lecture's run: the lecturer's page has made it
            self.state.apply_each({k: v for k, v in {**Scenario.defaults(), **values}.items()
                                   if k == "replan" or shown[k] != v}, refused)

    def view_parameters(self) -> dict[str, param.Parameter]:
        """The link's names that say how this page shows its scenario, not which one (not in :meth:`link`,
        so neither a lecture's link nor *Copy link* passes them on)."""
        return {"present": self.param.present}

    def sync_url(self) -> None:
        """Mirror the scenario, the replanning mode and presentation mode in the page's URL (shareable
        link), one history entry per scenario shown: back and forward go to the entry's scenario.

        The link's values are read strictly (:func:`app.query.read_link`); those
        that are malformed, repeated or that the scenario rejects are skipped one
        by one and reported in the page, and the URL then shows the values kept.
        The values of each result shown enter the URL :data:`LINK_DELAY_MS` after
        it (a refused value never does), as a new history entry
        (:class:`app.history.PageHistory`), or in place of the entry shown when
        the page went there by back or forward, or follows a lecture (the
        lecture's scenarios would fill its history, and back would leave the
        lecture for an earlier scenario of the lecturer's).
        """
        location = pn.state.location
        if location is None:
            return
        state = self.state
        values, refused = self.read_link(location.search)
        view, view_refused = read_link(location.search, self.view_parameters(), lambda _name: None)
        if "present" in view:
            self.present = view["present"]
        if "auto_replan" in values:
            state.auto_replan = values.pop("auto_replan")
        if values or refused or view_refused:
            state.apply_each(values, [*refused, *view_refused])
        self.asked = self._here = location.search
        self.history = PageHistory(on_popped=self._popped)
        self._write_link()                     # in place: the link shows the values kept, not the refused ones
        doc = pn.state.curdoc
        link_due = False

        def write_link() -> None:
            """The link says the result shown, unless a newer request is on its way (its result writes
            it: a result of before back or forward would otherwise take the entry gone to)."""
            nonlocal link_due
            link_due = False
            if state.result.values == state.scenario.values():
                self._write_link(state.result.values)

        def published(_event) -> None:
            """A result is shown: the link follows it LINK_DELAY_MS later, once the browser has drawn
            it (sent with it, or before it, the browser's new address and its answer came first)."""
            nonlocal link_due
            if not link_due:
                link_due = True
                doc.add_timeout_callback(write_link, LINK_DELAY_MS)

        if doc is not None:
            state.param.watch(published, "result")

    def _synced(self, values: dict) -> dict[str, object]:
        """Every value the URL holds, of the scenario ``values`` and of this page."""
        return {**{k: values[k] for k in self.link_parameters() if k != "auto_replan"},
                "auto_replan": self.state.auto_replan, "present": self.present}

    def _stated(self, search: str) -> dict[str, object]:
        """Every value the URL holds, as the query ``search`` states it (a name it lacks: the default)."""
        parameters = {**self.link_parameters(), **self.view_parameters()}
        values, _ = read_link(search, parameters, lambda _name: None)
        return {k: values.get(k, p.default) for k, p in parameters.items()}

    def _write_link(self, values: dict | None = None) -> None:
        """Show the scenario ``values`` (by default the scenario's) and this page's view in the URL:
        as a new history entry when they are another scenario than the entry's, else in its place
        (the view changed, the page went to the entry by back or forward, or it follows a lecture)."""
        values = values if values is not None else self.state.scenario.values()
        navigated, self._navigated = self._navigated == values, None
        parameters = {**self.link_parameters(), **self.view_parameters()}
        now = self._synced(values)
        target = updated_link(self._here, {k: link_text(parameters[k], v) for k, v in now.items()},
                              {k: link_text(p, p.default) for k, p in parameters.items()})
        if target == self._here:
            return
        stated = self._stated(self._here)
        other = any(now[k] != stated[k] for k in self.link_parameters())
        push = other and not navigated and not (self.follows_lecture and self._entry_followed)
        if other:
            self._entry_followed = self.follows_lecture
        self._here = target
        self.history.write(target, push)

    def _popped(self, search: str) -> None:
        """Back or forward went to the entry of the query ``search``: show its scenario (the view, such
        as presentation mode, stays as it is, and the entry says so)."""
        self._here = search
        if self.shows_link(search):
            self._write_link()
        else:
            self.go_to(search)
            self._navigated = self.state.scenario.values()

    def __panel__(self) -> pn.Row:
        """The whole dashboard in one layout, as a notebook shows it: the sidebar's controls left of
        the main area (a served page is :meth:`template`). Built once; shown in a notebook, each
        publication's in-place changes of the views are sent to it (:func:`app.notebook.keep_in_step`)."""
        if self._notebook_layout is None:
            self._notebook_layout = pn.Row(pn.Column(*self.sidebar(), width=SIDEBAR_WIDTH), self.main_area(),
                                           sizing_mode="stretch_width", name="notebook_dashboard")
            keep_in_step(self.state, self._notebook_layout)
        return self._notebook_layout
