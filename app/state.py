"""The per-session state: one :class:`ftc_core.Scenario`, one computed :class:`~app.compute.Result`.

:class:`DashboardState` runs :mod:`app.compute` once per accepted change (a preset or a click sets
several parameters in one batch; :class:`app.admission.Admission` accepts, refuses and rolls back).
On a server (``background=True``) the work runs in the worker pool of :mod:`app.jobs`, off the event
loop; the latest request wins, stale results are dropped, and the run is published before its regions
unless they are ready within :data:`FIRST_WAIT_MS` (one patch). A run that diverges is a result, not a
refusal (its record stops where it diverged, its outcome failed).
"""
from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator, Sequence
from functools import partial

import panel as pn
import param

from .admission import Admission
from .compute import Result, complete, compute_run, is_shared
from .hold import held
from .jobs import WORKERS, LatestJob, run_cost
from .rules import check_page
from ftc_core import FrozenScenario, Scenario

log = logging.getLogger(__name__)

BUSY_DELAY_MS = 150          # a view shows that it is updating once its data is this late
INLINE_MAX_SAMPLES = 50_000  # a page's first run up to this size is computed as the page is built
FIRST_WAIT_MS = int(os.environ.get("FTC_FIRST_WAIT_MS", "40"))
"""How long [ms] a run waits for its regions, to be drawn with them in one go (``FTC_FIRST_WAIT_MS``: a
test that needs one message for both sets it large, whatever the machine's speed)."""


class DashboardState(param.Parameterized):
    """One session's scenario and its latest good :class:`Result`.

    Every accepted change of the scenario (one parameter, or a batch from a
    preset, a click or a link) triggers one computation. A change that
    :mod:`ftc_core` or the page's budget rejects is rolled back to the latest
    accepted request (shown, or being computed); one whose computation fails
    unexpectedly, to the values of the shown result. A run that diverges is shown
    (up to its divergence), not refused. :attr:`message` says what was
    refused (by the slider's label, with the range it allows) and why, and
    :attr:`rejected` fires so that the widgets show the restored values. The
    page therefore never stays on a value that it does not plot.
    """

    scenario = param.ClassSelector(class_=Scenario, constant=True,
                                   doc="The single source of truth of this session.")
    auto_replan = param.Boolean(False, label="Replan automatically",
                                doc="Replan automatically as soon as a fault is classified.")
    result = param.ClassSelector(class_=Result, default=None, allow_None=True, constant=True,
                                 doc="Latest good result.")
    message = param.String("", constant=True,
                           doc="Why the latest change was not applied (empty when it was).")
    rejected = param.Event(doc="Fires after a rejected change has been rolled back.")
    background = param.Boolean(False, constant=True,
                                doc="Compute in the worker pool and publish on the session's event loop "
                                    "(a served page); else at once, in the caller's thread.")
    hidden = param.Selector(default="", objects=["", "class", "run"],
                            doc="What the page keeps from sight while the class votes on it (lecture mode): "
                                "\"class\", the fault class and what follows from it; \"run\", the run as well "
                                "(the time series show the reference and the limits only); \"\": nothing.")
    pinned = param.ClassSelector(class_=Result, default=None, allow_None=True,
                                 doc="A run kept drawn, dashed, beside the runs that follow (Pin this run, "
                                     ":mod:`app.pin`); None: none is pinned.")
    updating_run = param.Boolean(False, constant=True,
                                 doc="The time series are older than the latest change (shown as busy).")
    updating_regions = param.Boolean(False, constant=True,
                                     doc="The regions and the tolerance map are older than the latest change.")

    def __init__(self, scenario: Scenario | None = None, doc=None, **params):
        super().__init__(scenario=scenario if scenario is not None else Scenario(), **params)
        self._admission = Admission(self.scenario)
        # the session's document publishes the results on its event loop (without one: compute at once)
        self._doc = (doc if doc is not None else pn.state.curdoc) if self.background else None
        # computed in the pool, latest request first; a served page publishes once it has been rendered
        self._jobs = (LatestJob(self._doc, WORKERS, ready=False, started=self._launched)
                      if self._doc is not None else None)
        self._generation = 0          # of the latest request; a result of an older one is stale
        self._at_once = False         # a shared run shown at once (at_once_if_shared)
        self._rejected_at = -1        # the generation current when a change was last refused
        self._finished_at = -1        # the latest generation shown whole, or failed: its run alone is not shown
        names = [p for p in self.scenario.param if p != "name"]
        self.scenario.param.watch(self._on_scenario, names)
        self.recompute()
        if self._jobs is not None:
            pn.state.onload(self._on_load)      # at once where nothing is served (a notebook, tests)

    # -- user actions -------------------------------------------------------------
    def pin(self) -> None:
        """Keep the run shown drawn beside the next ones (until :meth:`unpin`)."""
        if self.result is not None:
            self.pinned = self.result

    def unpin(self) -> None:
        """Draw no pinned run any more."""
        self.pinned = None

    def apply_replanning(self) -> None:
        """Rerun the current scenario with the adapted reference (``Scenario.replan``)."""
        self.update(replan=True)

    def update(self, **values) -> bool:
        """Set several scenario parameters at once (one run); ``True`` if applied.

        The values are checked on a copy first (each parameter's range and the
        combinations of :meth:`Scenario.validate`); a rejected change leaves the
        scenario as it was and sets :attr:`message`. Unless ``replan`` is among
        the values, a change runs the original plan (or replans, with
        :attr:`auto_replan`).
        """
        values = {"replan": self.auto_replan, **values}
        if self.auto_replan:
            values["replan"] = True
        try:
            checked = self._admission.probe(values)
        except (ValueError, TypeError) as exc:
            self._reject(self._admission.refusal(values, exc), back_to=self._admission.accepted)
            return False
        self._admission.set_quietly(values)
        return self.recompute(checked)

    @contextlib.contextmanager
    def at_once_if_shared(self) -> Iterator[None]:
        """Within it, a change whose run another page of this process has computed is shown at once, in
        the change's own patch, without a job (:meth:`recompute`): for one change that many pages make
        alike (a lecture's followers, :meth:`app.dashboard.Dashboard.go_to`). Elsewhere a change goes to
        the pool even so, where a burst of changes is coalesced to its latest."""
        before, self._at_once = self._at_once, True
        try:
            yield
        finally:
            self._at_once = before

    def apply_each(self, values: dict, refused: Sequence[str] = ()) -> None:
        """Apply the acceptable ones of ``values`` (one run) and report the others.

        Used for values from a shared link, which may be out of bounds, malformed or
        contradict one another: the values that fit together are applied (all of
        them if they can be), each of the others is named with the range it
        allows now, after the ``refused`` ones (values of the link already refused,
        with the reason: :func:`app.query.read_link`).
        """
        bad = [*refused, *self._admission.apply_fitting(values, self.update)]
        if bad:
            self._reject("Some values of the link were ignored: " + "; ".join(bad))

    def load(self, values: dict) -> bool:
        """Reset the scenario to its defaults, then apply ``values`` (one run)."""
        return self.update(**{**Scenario.defaults(), **values})

    def set_target(self, F1: float, F2: float) -> bool:
        """Move the target, rounded to the sliders' step and clipped to their ranges.

        If the new target is refused, the target stays where it was and
        :attr:`message` says why (a run that diverges is shown, not refused). A target where the
        scenario already is (the second click of a double click) runs nothing.
        """
        new = {"F1_target": self._admission.on_slider("F1_target", F1),
               "F2_target": self._admission.on_slider("F2_target", F2)}
        if all(getattr(self.scenario, k) == v for k, v in new.items()):
            return True
        return self.update(**new)

    # -- machinery -----------------------------------------------------------------
    @param.depends("auto_replan", watch=True)
    def _on_auto(self) -> None:
        self.update(replan=self.auto_replan)

    def _on_scenario(self, *events: param.parameterized.Event) -> None:
        """A parameter was set directly (not through :meth:`update`): run it, or roll it back."""
        if self._admission.adjusting:
            return
        names = {e.name for e in events}
        want = self.auto_replan or ("replan" in names and self.scenario.replan)
        if self.scenario.replan != want:
            self._admission.set_quietly({"replan": want})
        try:
            checked = check_page(self.scenario)
        except ValueError as exc:
            asked = {e.name: e.new for e in events if e.name != "replan"}
            before = {e.name: e.old for e in events if e.name != "replan"}
            if len(asked) <= 1:
                self._reject(self._admission.refusal(asked, exc, now={**self.scenario.values(), **before}),
                             back_to=self._admission.accepted)
            else:                       # several at once (a link): keep those that fit together
                self._admission.set_quietly(before)
                self.apply_each(asked)
            return
        self.recompute(checked)

    def recompute(self, checked: FrozenScenario | None = None) -> bool:
        """Compute the current scenario (``checked``: it, as :meth:`Admission.probe
        <app.admission.Admission.probe>` checked it, not checked again); publish the result, or roll
        back and say why.

        In the background the computation is queued (``True`` means accepted); a
        request made while one runs replaces any queued one: only the latest is
        computed next, and a superseded result is never published.
        """
        self._generation += 1
        self._admission.accept(checked)
        if self._jobs is None:
            return self._compute_here(checked)
        if self._at_once and checked is not None and self._jobs.ready and is_shared(checked):
            # already computed for another page (a lecture's followers): shown now, in this change's
            # patch, without a job, its wait and the views' busy marks
            self._jobs.take()
            self._jobs.pool.updated()                     # an update all the same (the classroom builds in pauses)
            return self._compute_here(checked)
        request = checked if checked is not None else self.scenario.copy()
        self._jobs.request(partial(self._work, self._generation, request), run_cost(self.scenario))
        return True

    def settle_first(self) -> None:
        """Compute the first result now, in the caller's thread, if its run is small (at most
        :data:`INLINE_MAX_SAMPLES` samples): a page under construction then leaves with its plots
        filled (no second layout and drawing in the browser); a larger one waits for the pool."""
        s = self.scenario
        if self._jobs is None or self._jobs.ready or s.T_end / s.Ts > INLINE_MAX_SAMPLES or not self._jobs.take():
            return
        self._compute_here()

    def _on_load(self) -> None:
        """The browser has rendered the page: results may go out (before, they would reach a session
        not there yet, replayed in no particular order, or a page still loading)."""
        self._jobs.open()

    def _compute_here(self, checked: FrozenScenario | None = None) -> bool:
        scenario = checked if checked is not None else self.scenario
        try:
            result = complete(compute_run(scenario), scenario)
        except Exception as exc:
            self._failed(exc)
            return False
        self._publish(result, self._generation)
        return True

    def _launched(self) -> None:
        """The latest request went to the pool (on the event loop): its views say so if it is late."""
        self._doc.add_timeout_callback(partial(self._mark_busy, self._generation), BUSY_DELAY_MS)

    def _work(self, gen: int, scenario: Scenario | FrozenScenario):
        """In the pool: request ``gen``'s run, then its regions; returns what publishes them."""
        try:
            first = compute_run(scenario)
        except Exception as exc:
            return partial(self._done, gen, None, exc)
        self._jobs.send(partial(self._first_ready, gen, first))
        if gen != self._generation:                   # superseded: skip the regions of a stale run
            return None
        try:
            full = complete(first, scenario)
        except Exception as exc:
            return partial(self._done, gen, None, exc)
        return partial(self._done, gen, full, None)

    def _mark_busy(self, gen: int) -> None:
        if gen == self._generation and self._jobs.busy:
            with held(self._doc), param.edit_constant(self):
                self.param.update(updating_run=self.result is None or self.result.values != (
                    self.scenario.values()), updating_regions=True)

    def _first_ready(self, gen: int, result: Result) -> None:
        """The run of request ``gen`` is computed: show it in :data:`FIRST_WAIT_MS`, unless its
        regions are done by then and go out with it (one patch, one redraw of the page)."""
        self._doc.add_timeout_callback(partial(self._first, gen, result), FIRST_WAIT_MS)

    def _first(self, gen: int, result: Result) -> None:
        """The run of request ``gen`` is ready: show it, unless a newer request came in."""
        if gen == self._generation and self._finished_at != gen:   # callbacks may run out of order
            self._publish(result, gen)

    def _done(self, gen: int, result: Result | None, exc: Exception | None) -> None:
        """Request ``gen`` finished: publish or report it if it is still the latest."""
        if gen != self._generation:
            return
        if exc is not None:
            self._finished_at = gen                   # its run, still waiting, is not shown either
            with held(self._doc):
                self._failed(exc)
        else:
            self._publish(result, gen)

    def _publish(self, result: Result, gen: int) -> None:
        """Show ``result`` of request ``gen``; its success clears a refusal made before the request."""
        message = "" if gen > self._rejected_at else self.message
        if result.complete:
            self._finished_at = gen
        with held(self._doc), param.edit_constant(self):
            self.param.update(result=result, message=message, updating_run=False,
                              updating_regions=not result.complete and self.updating_regions)

    def _failed(self, exc: Exception) -> None:
        """The latest request failed: back to the shown result's values (the defaults if none)."""
        if isinstance(exc, ValueError):
            text = str(exc)
        else:                           # never a traceback in the page; the log keeps it
            log.error("computation failed", exc_info=exc)
            text = f"The computation failed ({type(exc).__name__}: {exc})"
        shown = self.result is not None
        self._reject(text, back_to=self.result.values if shown else Scenario.defaults(), recompute=not shown)
        self._admission.accept()
        with param.edit_constant(self):
            self.param.update(updating_run=False, updating_regions=False)

    def _reject(self, text: str, back_to: dict | None = None, recompute: bool = False) -> None:
        """Say why a change was refused; put the scenario back to the values ``back_to`` (if given).

        A value refused before computing goes back to the latest accepted request
        (which is shown, or will be once computed); a computation that fails goes
        back to the shown result, or with none shown yet to the defaults, which are
        then computed (``recompute``): that result keeps the message, as part of
        the refusal.
        """
        message, changed = self._admission.refuse(text, back_to)
        if changed and recompute:
            self.recompute()
        self._rejected_at = self._generation
        with param.edit_constant(self):
            self.message = message
        self.param.trigger("rejected")

