"""Fault classification (paper, Section 5): accommodable, dynamically severe, severe.

With the desired transfer time ``T_f,des = Tf`` and the largest acceptable one
``T_f,max = Tf_max``:

* **offline** -- the fault is known from the start (the paper's Fig. 5): the
  class follows from ``T_min`` of the Bezier (9) under the limits shifted by the
  fault, ``T_min <= Tf`` accommodable, ``<= Tf_max`` dynamically severe, else severe;
* **online** -- at the replanning instant ``t_r`` after a detected fault has
  settled (:mod:`ftc_core.detection`), from the reference state at ``t_r``: the
  fault is accommodable if the reference being followed keeps ``u*`` inside the
  shifted limits from ``t_r`` on; dynamically severe if the same path, slowed
  down after a C2 blend (:meth:`Reference.slowed`: ``F, F', F''`` continuous,
  so ``u*`` does not jump), fits and arrives by ``t_start + Tf_max``; the
  earliest such arrival is searched; otherwise severe.

For a severe fault a new target is proposed: the nearest point (Euclidean in
``(F1, F2)`` by default, or a weighted metric) reachable in the allowed time --
offline by the scenario's reference family (the Bezier (9)) within ``Tf_max``; online during the transfer by the
reference re-aimed at the new target (:meth:`Reference.retargeted`, C2 at
``t_r``), at its own pace or slowed down to arrive by ``t_start + Tf_max``;
online after the planned arrival by a C2 quintic from rest within ``Tf_max``.
The proposed target lies ``REPLAN_MARGIN`` beyond the boundary of what is
reachable, on the ray from the designated target.
Adapted transfer times carry a margin of ``REPLAN_MARGIN`` over the smallest
feasible one, so a small error of the estimated amplitude does not put the free
inputs on the saturation.

Online, a run has one class: the worst over its events (accommodable <
dynamically severe < severe), set by its *decisive* event (the earliest of the
worst); ``"no fault"`` when nothing is detected. Whether the plan itself fits
the fault-free limits is reported beside it (``plan_feasible``), since a plan
that saturates without any fault is not a matter of fault tolerance.

This module only classifies; :mod:`ftc_core.run` simulates and replans.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import display
from .detection import detect_faults
from .flatness import nominal_inputs
from .model import PAPER_BODY, RigidBody
from .reference import Reference, ReferenceFamily, family_of, quintic_reference
from .regions import min_transfer_time, nominal_limits
from .replanning import REPLAN_MARGIN, fits, min_remaining_time, nearest_reachable, postpone, retarget

ACCOMMODABLE, DYNAMICALLY_SEVERE, SEVERE = "accommodable", "dynamically severe", "severe"
FAULT_CLASSES = (ACCOMMODABLE, DYNAMICALLY_SEVERE, SEVERE)
NO_FAULT = "no fault"


@dataclass(frozen=True, kw_only=True, eq=False)
class Classification:
    """Outcome of :func:`ftc_core.classify`: of one event, or of a whole run.

    Frozen and built by keyword; its arrays are read-only copies, ``events`` a tuple; compared by identity.

    Attributes
    ----------
    fault_class : one of :data:`FAULT_CLASSES`, or :data:`NO_FAULT` (online, nothing detected)
    T_min : transfer time, counted from ``t_start``, that is feasible for the
        designated target under the fault (``inf`` if none). Offline: the
        smallest one of the reference family. Online: the planned one if the reference
        still fits, else the earliest arrival of the slowed path (``inf`` if severe).
        Without a fault: the fault-free ``T_min``
    Tf_des, Tf_max : desired and largest acceptable transfer times
    mode : ``"offline"`` or ``"online"``
    t_r : replanning instant (online, fault detected) or ``None``; of the decisive event for a run
    Fa_hat : (2,) fault amplitudes used (estimated online, true offline); for a run, all
        faults known at its last event
    target : (2,) designated target ``(F1, F2)``
    new_target : (2,) proposed target, if the reference to follow ends elsewhere, else ``None``
    arrival : time the reference to follow comes to rest [s]
    detected : whether a fault was detected (online) / is present (offline)
    reference : the reference to follow: kept, postponed or re-targeted (for a run, the
        adaptation of its last event that proposed one, else the original)
    events : for a run, per detection event its own Classification (online), a tuple
    note : why no adaptation was found, if so
    t_d : detection time of the event (online) or ``None``
    decisive : for a run, the event that set ``fault_class`` (the earliest of the worst)
    plan_feasible : whether the fault-free plan keeps ``u*`` inside the limits within ``Tf``
    T_min_fault_free : smallest fault-free transfer time of the designated transfer
    adapted : whether ``reference`` differs from the reference the event was classified on
    """

    fault_class: str
    T_min: float
    Tf_des: float
    Tf_max: float
    mode: str
    t_r: float | None
    Fa_hat: np.ndarray
    target: np.ndarray
    new_target: np.ndarray | None
    arrival: float
    detected: bool
    reference: Reference
    events: tuple = ()
    note: str = ""
    t_d: float | None = None
    decisive: "Classification | None" = None
    plan_feasible: bool = True
    T_min_fault_free: float = 0.0
    adapted: bool = False

    def __post_init__(self):
        for name in ("Fa_hat", "target", "new_target"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _read_only(value))
        object.__setattr__(self, "events", tuple(self.events))

    @property
    def code(self) -> int:
        """0 accommodable, 1 dynamically severe, 2 severe; -1 no fault."""
        return FAULT_CLASSES.index(self.fault_class) if self.fault_class in FAULT_CLASSES else -1

    def __repr__(self) -> str:
        return display.text("Classification", display.classification_rows(self))

    def _repr_html_(self) -> str:
        """A summary table for Jupyter (:mod:`ftc_core.display`)."""
        return display.html("Classification", display.classification_rows(self))


def _read_only(values) -> np.ndarray:
    """A read-only float copy of ``values``."""
    a = np.array(values, dtype=float)
    a.setflags(write=False)
    return a


def class_of(T_min, Tf: float, Tf_max: float) -> np.ndarray:
    """Class code per ``T_min``: 0 if ``<= Tf``, 1 if ``<= Tf_max``, else 2."""
    T_min = np.asarray(T_min)
    return np.where(T_min <= Tf, 0, np.where(T_min <= Tf_max, 1, 2))


def fault_free_T_min(scenario, body: RigidBody = PAPER_BODY, family: ReferenceFamily | str | None = None) -> float:
    """Smallest fault-free transfer time of the scenario's designated transfer (in ``family``,
    default the scenario's)."""
    s = scenario
    u_min, u_max = nominal_limits(s)
    return float(min_transfer_time((s.F1_start, s.F2_start), s.F1_target, s.F2_target, u_min, u_max,
                                   family=s.family if family is None else family, body=body))


def classify_offline(scenario, Fa=None, metric=(1.0, 1.0), body: RigidBody = PAPER_BODY,
                     family: ReferenceFamily | str | None = None) -> Classification:
    """Classify the step fault ``Fa`` (default: the scenario's ``fa1, fa2``) known from the start,
    for transfers of ``family`` (default the scenario's)."""
    s = scenario
    family = family_of(s.family if family is None else family)
    Fa = np.array([s.fa1, s.fa2] if Fa is None else Fa, dtype=float)
    start, target = np.array([s.F1_start, s.F2_start]), np.array([s.F1_target, s.F2_target])
    u_min, u_max = nominal_limits(s, Fa)

    def T_min_to(F1, F2):
        return min_transfer_time(start, F1, F2, u_min, u_max, family=family, body=body)

    T_min = float(T_min_to(*target))
    code = int(class_of(T_min, s.Tf, s.Tf_max))
    new_target = None
    if code == 0:
        Tf_new, goal = s.Tf, target
    elif code == 1:
        Tf_new, goal = min(T_min * (1 + REPLAN_MARGIN), s.Tf_max), target
    else:
        limit = s.Tf_max / (1 + REPLAN_MARGIN)
        new_target = nearest_reachable(target, lambda F1, F2: T_min_to(F1, F2) <= limit,
                                       radius=np.hypot(*(target - start)) + 1.0, weights=metric)
        goal = target if new_target is None else new_target
        T_new = float(T_min_to(*goal))
        Tf_new = min(max(s.Tf, T_new * (1 + REPLAN_MARGIN)), s.Tf_max) if np.isfinite(T_new) else s.Tf
    T_free = fault_free_T_min(s, body, family)
    return Classification(fault_class=FAULT_CLASSES[code], T_min=T_min, Tf_des=s.Tf, Tf_max=s.Tf_max,
                          mode="offline", t_r=None, Fa_hat=Fa, target=target, new_target=new_target,
                          arrival=s.t_start + Tf_new, detected=bool(np.any(Fa != 0)),
                          reference=family(s.t_start, Tf_new, start, goal),
                          plan_feasible=T_free <= s.Tf, T_min_fault_free=T_free)


def classify_event(scenario, ref: Reference, t_r: float, Fa_hat, metric=(1.0, 1.0), t_d: float | None = None,
                   body: RigidBody = PAPER_BODY) -> Classification:
    """Classify, at ``t_r``, the faults ``Fa_hat`` for a loop following ``ref``; propose the adaptation."""
    s = scenario
    Fa_hat = np.asarray(Fa_hat, dtype=float)
    u_min, u_max = nominal_limits(s, Fa_hat)
    target, st = ref.target, ref.state(t_r)
    during = t_r < ref.arrival
    T_allow = (s.t_start + s.Tf_max - t_r) if during else s.Tf_max
    new_target, new_ref, note = None, ref, ""
    slowed = None
    if fits(ref, t_r, u_min, u_max, body=body):
        code, T_min = 0, ref.arrival - s.t_start
    else:
        slowed = postpone(ref, t_r, u_min, u_max, t_r + T_allow, body)
        code = 1 if slowed is not None else 2
        T_min = slowed[2].arrival - s.t_start if slowed is not None else np.inf
    if code == 1:
        kappa, delta, new_ref = slowed
        with_margin = ref.slowed(t_r, kappa / (1 + REPLAN_MARGIN), delta)   # 5 % slower than the fastest fit
        if with_margin.arrival <= t_r + T_allow and fits(with_margin, t_r, u_min, u_max, body=body):
            new_ref = with_margin
    elif code == 2 and during:
        aimed = retarget(ref, t_r, u_min, u_max, t_r + T_allow, metric, body)
        if aimed is None:
            note = _no_target_note(st, u_min, u_max, body)
        else:
            new_ref, new_target = aimed, aimed.target
    elif code == 2:
        limit = T_allow / (1 + REPLAN_MARGIN)

        def T_rest(F1, F2):
            return min_remaining_time(st, F1, F2, u_min, u_max, limit, body)

        new_target = nearest_reachable(target, lambda F1, F2: T_rest(F1, F2) <= limit,
                                       radius=np.hypot(*(target - st[:, 0])) + 1.0, weights=metric)
        if new_target is not None:
            T_new = float(T_rest(*new_target))
            new_ref = ref.then(t_r, quintic_reference(t_r, max(T_new * (1 + REPLAN_MARGIN), 1e-3), st,
                                                      new_target))
        else:
            note = _no_target_note(st, u_min, u_max, body)
    return Classification(fault_class=FAULT_CLASSES[code], T_min=T_min, Tf_des=s.Tf, Tf_max=s.Tf_max,
                          mode="online", t_r=t_r, Fa_hat=Fa_hat, target=target, new_target=new_target,
                          arrival=new_ref.arrival, detected=True, reference=new_ref, note=note, t_d=t_d,
                          adapted=new_ref is not ref)


def _no_target_note(st, u_min, u_max, body: RigidBody) -> str:
    """Explain why no target can be reached from the reference state ``st``."""
    u = np.array(nominal_inputs(st.reshape(6), body), dtype=float)
    bad = [i + 1 for i in (0, 1) if not u_min[i] <= u[i] <= u_max[i]]
    if bad:
        i = bad[0]
        return (f"u{i}* = {u[i - 1]:.3g} at t_r is already outside the shifted limits "
                f"[{u_min[i - 1]:.3g}, {u_max[i - 1]:.3g}]: no C2 continuation avoids the saturation")
    return "no target is reachable within the allowed time"


def online_events(scenario, sim, adapt: bool, metric=(1.0, 1.0), rerun=None, body: RigidBody = PAPER_BODY,
                  estimator=None):
    """Detect faults in ``sim`` (whose fault estimates came from ``estimator``, an object or a name,
    default the scenario's) and classify each detection event in turn.

    At each event all faults detected so far (settled by ``t_r``) are used. With
    ``adapt`` the reference is switched at ``t_r`` and ``rerun(ref)`` gives the
    simulation that follows it (needed to see later events). Returns
    ``(events, sim, ref)`` with the final simulation and reference.
    """
    s = scenario
    estimator = s.estimator if estimator is None else estimator
    ref = sim.ref_original
    events, Fa_hat, done = [], np.zeros(2), set()
    while True:
        dets = [d for d in detect_faults(sim.t, sim.fault_estimate, s.noise, s.T_win, s.Ts, estimator, body)
                if d.actuator not in done]
        if not dets:
            return events, sim, ref
        t_r = dets[0].t_r
        for d in dets:
            if d.t_d + s.T_win <= t_r:                   # settled by t_r: part of this event
                Fa_hat[d.actuator] = d.amplitude
                done.add(d.actuator)
        ev = classify_event(s, ref, t_r, Fa_hat.copy(), metric, t_d=dets[0].t_d, body=body)
        events.append(ev)
        if adapt and ev.reference is not ref:
            ref = ev.reference
            sim = rerun(ref)


def summarize(scenario, events: list, ref: Reference, body: RigidBody = PAPER_BODY,
              family: ReferenceFamily | str | None = None) -> Classification:
    """One Classification for a run that followed ``ref`` (its original reference).

    The class is the worst over ``events``, set by the decisive event (the earliest
    of the worst), whose ``t_d``, ``t_r``, ``T_min`` and note the run reports. The
    amplitudes are those of the last event, which knows all faults; the reference
    to follow is the adaptation of the last event that proposed one (replanned, the
    chain of adaptations the run followed), else ``ref``. Without events the class
    is :data:`NO_FAULT`. ``plan_feasible`` and ``T_min_fault_free`` come from the
    fault-free transfer (in ``family``, default the scenario's) in either case.
    """
    s = scenario
    T_free = fault_free_T_min(s, body, family)
    target = np.array([s.F1_target, s.F2_target])
    if not events:
        return Classification(fault_class=NO_FAULT, T_min=T_free, Tf_des=s.Tf, Tf_max=s.Tf_max, mode="online",
                              t_r=None, Fa_hat=np.zeros(2), target=target, new_target=None,
                              arrival=ref.arrival, detected=False, reference=ref,
                              plan_feasible=T_free <= s.Tf, T_min_fault_free=T_free)
    worst = max(ev.code for ev in events)
    decisive = next(ev for ev in events if ev.code == worst)
    follow = next((ev.reference for ev in reversed(events) if ev.adapted), ref)
    goal = follow.target
    new_target = None if np.allclose(goal, target, rtol=0, atol=1e-9) else goal
    return Classification(fault_class=decisive.fault_class, T_min=decisive.T_min, Tf_des=s.Tf, Tf_max=s.Tf_max,
                          mode="online", t_r=decisive.t_r, Fa_hat=events[-1].Fa_hat, target=target,
                          new_target=new_target, arrival=follow.arrival, detected=True, reference=follow,
                          events=events, note=decisive.note, t_d=decisive.t_d, decisive=decisive,
                          plan_feasible=T_free <= s.Tf, T_min_fault_free=T_free, adapted=follow is not ref)
