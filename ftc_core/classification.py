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
offline by the Bezier (9) within ``Tf_max``; online during the transfer by the
reference re-aimed at the new target (:meth:`Reference.retargeted`, C2 at
``t_r``), at its own pace or slowed down to arrive by ``t_start + Tf_max``;
online after the planned arrival by a C2 quintic from rest within ``Tf_max``.
The proposed target lies ``REPLAN_MARGIN`` beyond the boundary of what is
reachable, on the ray from the designated target.
Adapted transfer times carry a margin of ``REPLAN_MARGIN`` over the smallest
feasible one, so a small error of the estimated amplitude does not put the free
inputs on the saturation.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from .detection import detect_faults
from .flatness import u1_nominal, u2_nominal
from .reference import DEG, Reference, _horner3, bezier_reference, quintic_coefficients, quintic_reference
from .regions import min_transfer_time, nominal_limits

ACCOMMODABLE, DYNAMICALLY_SEVERE, SEVERE = "accommodable", "dynamically severe", "severe"
FAULT_CLASSES = (ACCOMMODABLE, DYNAMICALLY_SEVERE, SEVERE)
REPLAN_MARGIN = 0.05
N_CHECK = 160            # samples of a candidate quintic checked against the limits
N_T_GRID = 40            # remaining times tried (geometric grid) before bisection
BLEND_TIMES = (0.25, 0.5, 1.0)   # C2 blend durations tried when slowing down [s]
N_KAPPA = 24             # slow-down factors tried (from 1 down) before bisection


@dataclass
class Classification:
    """Outcome of :func:`classify`.

    Attributes
    ----------
    fault_class : one of :data:`FAULT_CLASSES`
    T_min : transfer time, counted from ``t_start``, that is feasible for the
        designated target under the fault (``inf`` if none). Offline: the
        smallest one of the Bezier (9). Online: the planned one if the reference
        still fits, else the smallest one of the C2 quintic from ``t_r``
    Tf_des, Tf_max : desired and largest acceptable transfer times
    mode : ``"offline"`` or ``"online"``
    t_r : replanning instant (online, fault detected) or ``None``
    Fa_hat : (2,) fault amplitudes used (estimated online, true offline)
    target : (2,) designated target ``(F1, F2)``
    new_target : (2,) proposed target for a severe fault, else ``None``
    arrival : time the reference to follow comes to rest [s]
    detected : whether a fault was detected (online) / is present (offline)
    reference : the reference to follow: kept, postponed or re-targeted
    events : per detection event, its own Classification (online)
    note : why no adaptation was found, if so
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
    events: list = field(default_factory=list)
    note: str = ""

    @property
    def code(self) -> int:
        """0 accommodable, 1 dynamically severe, 2 severe."""
        return FAULT_CLASSES.index(self.fault_class)


def class_of(T_min, Tf: float, Tf_max: float) -> np.ndarray:
    """Class code per ``T_min``: 0 if ``<= Tf``, 1 if ``<= Tf_max``, else 2."""
    T_min = np.asarray(T_min)
    return np.where(T_min <= Tf, 0, np.where(T_min <= Tf_max, 1, 2))


# --- feasibility of the C2 quintic from a moving state (online) ----------------------------

@njit(cache=True, error_model="numpy")
def _quintic_ok(st, F1t, F2t, T, lo1, lo2, hi1, hi2):
    """Does the quintic from state ``st`` (2x3) to rest at the target in ``T`` keep ``u*`` inside?"""
    if not (lo1 <= 0.0 <= hi1) or F1t <= 0.0:
        return False
    Bt = -0.05 * F1t * F2t
    if Bt < lo2 or Bt > hi2:
        return False
    c = np.empty((1, 2, DEG + 1))
    c[0, 0] = quintic_coefficients(st[0, 0], st[0, 1], st[0, 2], F1t, T)
    c[0, 1] = quintic_coefficients(st[1, 0], st[1, 1], st[1, 2], F2t, T)
    for k in range(N_CHECK + 1):
        s = T * k / N_CHECK
        F1, dF1, _ = _horner3(c, 0, 0, s)
        F2, dF2, ddF2 = _horner3(c, 0, 1, s)
        if F1 <= 0.0:
            return False
        u1, u2 = u1_nominal(F1, dF1, F2, dF2), u2_nominal(F1, dF1, F2, dF2, ddF2)
        if u1 < lo1 or u1 > hi1 or u2 < lo2 or u2 > hi2:
            return False
    return True


@njit(cache=True, error_model="numpy")
def _min_remaining_one(st, F1t, F2t, T_upper, lo1, lo2, hi1, hi2):
    at_rest = abs(st[0, 1]) + abs(st[0, 2]) + abs(st[1, 1]) + abs(st[1, 2]) < 1e-12
    if at_rest and abs(st[0, 0] - F1t) + abs(st[1, 0] - F2t) < 1e-12:
        Bt = -0.05 * F1t * F2t
        return 0.0 if (lo1 <= 0.0 <= hi1 and lo2 <= Bt <= hi2) else np.inf
    T_lo = T_upper * 1e-3
    prev = 0.0
    for j in range(N_T_GRID):
        T = T_lo * (T_upper / T_lo) ** (j / (N_T_GRID - 1))
        if _quintic_ok(st, F1t, F2t, T, lo1, lo2, hi1, hi2):
            a, b = prev, T
            for _ in range(20):
                mid = 0.5 * (a + b)
                if mid > 0.0 and _quintic_ok(st, F1t, F2t, mid, lo1, lo2, hi1, hi2):
                    b = mid
                else:
                    a = mid
            return b
        prev = T
    return np.inf


@njit(cache=True, parallel=True, error_model="numpy")
def _min_remaining(st, F1t, F2t, T_upper, lo1, lo2, hi1, hi2):
    out = np.empty(F1t.size)
    for i in prange(F1t.size):
        out[i] = _min_remaining_one(st, F1t[i], F2t[i], T_upper, lo1, lo2, hi1, hi2)
    return out


def min_remaining_time(state, F1_target, F2_target, u_min, u_max, T_upper: float) -> np.ndarray:
    """Smallest ``T`` in ``(0, T_upper]`` for which the C2 quintic from ``state``
    (``[[F1, F1', F1''], [F2, F2', F2'']]``) to rest at the target keeps ``u*`` in
    ``[u_min, u_max]`` (``inf`` if none; 0 if already resting at an admissible target).
    Broadcasts over the targets."""
    F1t, F2t = np.broadcast_arrays(np.asarray(F1_target, dtype=float), np.asarray(F2_target, dtype=float))
    out = _min_remaining(np.asarray(state, dtype=float), np.ascontiguousarray(F1t).ravel(),
                         np.ascontiguousarray(F2t).ravel(), float(T_upper),
                         float(u_min[0]), float(u_min[1]), float(u_max[0]), float(u_max[1]))
    return out.reshape(F1t.shape)


# --- nearest reachable target -------------------------------------------------------------

def nearest_reachable(target, reachable, radius: float, weights=(1.0, 1.0), n_dir: int = 72, n_rad: int = 40):
    """Nearest point to ``target`` for which ``reachable(F1, F2) -> bool array`` holds.

    Metric ``sqrt(w1 dF1^2 + w2 dF2^2)`` (Euclidean by default). Rays in ``n_dir``
    directions are sampled at ``n_rad`` radii up to ``radius`` (doubled up to
    three times if nothing is found); the best rays are refined by bisection.
    Returns ``None`` if no reachable point is found.
    """
    target = np.asarray(target, dtype=float)
    w = np.sqrt(np.asarray(weights, dtype=float))
    ang = np.linspace(0, 2 * np.pi, n_dir, endpoint=False)
    dirs = np.column_stack([np.cos(ang), np.sin(ang)]) / w          # unit length in the metric
    for _ in range(4):
        r = np.linspace(radius / n_rad, radius, n_rad)
        P = target + r[None, :, None] * dirs[:, None, :]
        ok = reachable(P[..., 0], P[..., 1]) & (P[..., 0] > 0)
        if ok.any():
            break
        radius *= 2
    else:
        return None
    first = np.where(ok.any(axis=1), ok.argmax(axis=1), n_rad)       # first reachable radius per ray
    best_r, best = np.inf, None
    for d in np.argsort(first)[:5]:
        if first[d] == n_rad:
            continue
        a, b = (r[first[d] - 1] if first[d] > 0 else 0.0), r[first[d]]
        for _ in range(25):
            mid = 0.5 * (a + b)
            p = target + mid * dirs[d]
            if p[0] > 0 and reachable(np.array([p[0]]), np.array([p[1]]))[0]:
                b = mid
            else:
                a = mid
        if b < best_r:
            best_r, best = b, target + b * dirs[d]
    return best


# --- classification ------------------------------------------------------------------------

def _fits(ref: Reference, t_from: float, u_min, u_max, n: int = 400) -> bool:
    """Does ``ref`` keep ``u*`` inside ``[u_min, u_max]`` from ``t_from`` on (rest included)?"""
    t = np.linspace(t_from, max(t_from, ref.arrival), n)
    R = ref(np.append(t, t[-1] + 1.0))
    if np.any(R[:, 0] <= 0):
        return False
    u1 = u1_nominal(R[:, 0], R[:, 1], R[:, 3], R[:, 4])
    u2 = u2_nominal(R[:, 0], R[:, 1], R[:, 3], R[:, 4], R[:, 5])
    return bool(np.all((u1 >= u_min[0]) & (u1 <= u_max[0]) & (u2 >= u_min[1]) & (u2 <= u_max[1])))


def slowest(ref: Reference, t_r: float, delta: float, deadline: float) -> float:
    """Slow-down factor with which :meth:`Reference.slowed` arrives exactly at ``deadline``:
    ``t_r + delta + (t_a - t_r - delta (1 + k) / 2) / k = deadline``."""
    k = (ref.arrival - t_r - 0.5 * delta) / max(deadline - t_r - 0.5 * delta, 1e-9)
    return float(min(1.0, max(1e-3, k)))


def _linear_family(ref: Reference, t_r: float, variant, n: int = 400):
    """Samples of ``variant(ref re-aimed at target + D)`` as ``Ra + D * Rb`` (the family
    is linear in the offset ``D``), on a grid from ``t_r`` to the arrival plus rest."""
    base = variant(ref)
    unit = variant(ref.retargeted(t_r, ref.target + 1.0))
    t = np.append(np.linspace(t_r, base.arrival, n), base.arrival + 1.0)
    Ra = base(t)
    return Ra, unit(t) - Ra


def retarget(ref: Reference, t_r: float, u_min, u_max, deadline: float, metric=(1.0, 1.0)):
    """Nearest target to which ``ref`` can be re-aimed at ``t_r`` and arrive by ``deadline``
    with ``u*`` inside the limits: at its own pace, or slowed to arrive at the deadline.
    Returns the re-aimed (and, if needed, postponed) reference, or ``None``."""
    delta = min(BLEND_TIMES[1], 0.5 * (ref.arrival - t_r))
    k_min = slowest(ref, t_r, delta, deadline)
    families = [_linear_family(ref, t_r, lambda r: r)]
    if k_min < 1.0:
        families.append(_linear_family(ref, t_r, lambda r: r.slowed(t_r, k_min, delta)))
    target = ref.target

    def reachable(F1, F2):
        D1 = (np.asarray(F1) - target[0])[..., None]
        D2 = (np.asarray(F2) - target[1])[..., None]
        ok = np.zeros(np.shape(F1), dtype=bool)
        for Ra, Rb in families:
            F1t, dF1 = Ra[:, 0] + D1 * Rb[:, 0], Ra[:, 1] + D1 * Rb[:, 1]
            F2t, dF2, ddF2 = Ra[:, 3] + D2 * Rb[:, 3], Ra[:, 4] + D2 * Rb[:, 4], Ra[:, 5] + D2 * Rb[:, 5]
            with np.errstate(divide="ignore", invalid="ignore"):
                u1, u2 = u1_nominal(F1t, dF1, F2t, dF2), u2_nominal(F1t, dF1, F2t, dF2, ddF2)
            inside = ((F1t > 0) & (u1 >= u_min[0]) & (u1 <= u_max[0])
                      & (u2 >= u_min[1]) & (u2 <= u_max[1]))
            ok |= inside.all(axis=-1)
        return ok

    found = nearest_reachable(target, reachable, radius=np.hypot(*(target - ref.start)) + 1.0, weights=metric)
    if found is None:
        return None
    goal = target + (1 + REPLAN_MARGIN) * (found - target)     # a margin inside the reachable set
    if not reachable(np.array([goal[0]]), np.array([goal[1]]))[0]:
        goal = found
    aimed = ref.retargeted(t_r, goal)
    if _fits(aimed, t_r, u_min, u_max):
        return aimed
    slowed = postpone(aimed, t_r, u_min, u_max, deadline)
    return aimed.slowed(t_r, k_min, delta) if slowed is None else slowed[2]


def postpone(ref: Reference, t_r: float, u_min, u_max, deadline: float):
    """Earliest arrival, by ``deadline``, of ``ref`` slowed down after ``t_r`` that fits the limits.

    For each blend time in :data:`BLEND_TIMES` the slow-down factor ``kappa`` is
    lowered from 1 until the slowed reference fits, then refined by bisection.
    Returns ``(kappa, delta, slowed_reference)`` of the earliest arrival, or ``None``.
    """
    if t_r >= ref.arrival:
        return None
    best = None
    for delta in BLEND_TIMES:
        delta = min(delta, 0.5 * (ref.arrival - t_r))
        if deadline - t_r - delta <= 0:
            continue
        k_min = slowest(ref, t_r, delta, deadline)
        fits = lambda k: _fits(ref.slowed(t_r, k, delta), t_r, u_min, u_max)  # noqa: E731
        prev = None
        for k in np.linspace(1.0, k_min, N_KAPPA):
            if fits(k):
                if prev is not None:
                    a, b = k, prev                        # a fits, b does not
                    for _ in range(12):
                        mid = 0.5 * (a + b)
                        a, b = (mid, b) if fits(mid) else (a, mid)
                    k = a
                cand = ref.slowed(t_r, k, delta)
                if cand.arrival <= deadline + 1e-9 and (best is None or cand.arrival < best[2].arrival):
                    best = (k, delta, cand)
                break
            prev = k
    return best


def classify_offline(scenario, Fa=None, metric=(1.0, 1.0)) -> Classification:
    """Classify the step fault ``Fa`` (default: the scenario's ``fa1, fa2``) known from the start."""
    s = scenario
    Fa = np.array([s.fa1, s.fa2] if Fa is None else Fa, dtype=float)
    start, target = np.array([s.F1_start, s.F2_start]), np.array([s.F1_target, s.F2_target])
    u_min, u_max = nominal_limits(s, Fa)
    T_min = float(min_transfer_time(start, target[0], target[1], u_min, u_max))
    code = int(class_of(T_min, s.Tf, s.Tf_max))
    new_target = None
    if code == 0:
        Tf_new, goal = s.Tf, target
    elif code == 1:
        Tf_new, goal = min(T_min * (1 + REPLAN_MARGIN), s.Tf_max), target
    else:
        limit = s.Tf_max / (1 + REPLAN_MARGIN)
        new_target = nearest_reachable(
            target, lambda F1, F2: min_transfer_time(start, F1, F2, u_min, u_max) <= limit,
            radius=np.hypot(*(target - start)) + 1.0, weights=metric)
        goal = target if new_target is None else new_target
        T_new = float(min_transfer_time(start, goal[0], goal[1], u_min, u_max))
        Tf_new = min(max(s.Tf, T_new * (1 + REPLAN_MARGIN)), s.Tf_max) if np.isfinite(T_new) else s.Tf
    return Classification(FAULT_CLASSES[code], T_min, s.Tf, s.Tf_max, "offline", None, Fa, target,
                          new_target, s.t_start + Tf_new, bool(np.any(Fa != 0)),
                          bezier_reference(s.t_start, Tf_new, start, goal))


def classify_event(scenario, ref: Reference, t_r: float, Fa_hat, metric=(1.0, 1.0)) -> Classification:
    """Classify, at ``t_r``, the faults ``Fa_hat`` for a loop following ``ref``; propose the adaptation."""
    s = scenario
    Fa_hat = np.asarray(Fa_hat, dtype=float)
    u_min, u_max = nominal_limits(s, Fa_hat)
    target, st = ref.target, ref.state(t_r)
    during = t_r < ref.arrival
    T_allow = (s.t_start + s.Tf_max - t_r) if during else s.Tf_max
    new_target, new_ref, note = None, ref, ""
    slowed = None
    if _fits(ref, t_r, u_min, u_max):
        code, T_min = 0, ref.arrival - s.t_start
    else:
        slowed = postpone(ref, t_r, u_min, u_max, t_r + T_allow)
        code = 1 if slowed is not None else 2
        T_min = slowed[2].arrival - s.t_start if slowed is not None else np.inf
    if code == 1:
        kappa, delta, new_ref = slowed
        with_margin = ref.slowed(t_r, kappa / (1 + REPLAN_MARGIN), delta)   # 5 % slower than the fastest fit
        if with_margin.arrival <= t_r + T_allow and _fits(with_margin, t_r, u_min, u_max):
            new_ref = with_margin
    elif code == 2 and during:
        aimed = retarget(ref, t_r, u_min, u_max, t_r + T_allow, metric)
        if aimed is None:
            note = _no_target_note(st, u_min, u_max)
        else:
            new_ref, new_target = aimed, aimed.target
    elif code == 2:
        limit = T_allow / (1 + REPLAN_MARGIN)
        new_target = nearest_reachable(
            target, lambda F1, F2: min_remaining_time(st, F1, F2, u_min, u_max, limit) <= limit,
            radius=np.hypot(*(target - st[:, 0])) + 1.0, weights=metric)
        if new_target is not None:
            T_new = float(min_remaining_time(st, new_target[0], new_target[1], u_min, u_max, limit))
            new_ref = ref.then(t_r, quintic_reference(t_r, max(T_new * (1 + REPLAN_MARGIN), 1e-3), st,
                                                      new_target))
        else:
            note = _no_target_note(st, u_min, u_max)
    return Classification(FAULT_CLASSES[code], T_min, s.Tf, s.Tf_max, "online", t_r, Fa_hat, target,
                          new_target, new_ref.arrival, True, new_ref, note=note)


def _no_target_note(st, u_min, u_max) -> str:
    """Explain why no target can be reached from the reference state ``st``."""
    u = np.array([u1_nominal(st[0, 0], st[0, 1], st[1, 0], st[1, 1]),
                  u2_nominal(st[0, 0], st[0, 1], st[1, 0], st[1, 1], st[1, 2])])
    bad = [i + 1 for i in (0, 1) if not u_min[i] <= u[i] <= u_max[i]]
    if bad:
        i = bad[0]
        return (f"u{i}* = {u[i - 1]:.3g} at t_r is already outside the shifted limits "
                f"[{u_min[i - 1]:.3g}, {u_max[i - 1]:.3g}]: no C2 continuation avoids the saturation")
    return "no target is reachable within the allowed time"


def online_events(scenario, sim, adapt: bool, metric=(1.0, 1.0), rerun=None):
    """Detect faults in ``sim`` and classify each detection event in turn.

    At each event all faults detected so far (settled by ``t_r``) are used. With
    ``adapt`` the reference is switched at ``t_r`` and ``rerun(ref)`` gives the
    simulation that follows it (needed to see later events). Returns
    ``(events, sim, ref)`` with the final simulation and reference.
    """
    s = scenario
    ref = sim.ref_original
    events, Fa_hat, done = [], np.zeros(2), set()
    while True:
        dets = [d for d in detect_faults(sim.t, sim.fault_estimate, s.noise, s.T_win, s.Ts)
                if d.actuator not in done]
        if not dets:
            return events, sim, ref
        t_r = dets[0].t_r
        for d in dets:
            if d.t_d + s.T_win <= t_r:                   # settled by t_r: part of this event
                Fa_hat[d.actuator] = d.amplitude
                done.add(d.actuator)
        ev = classify_event(s, ref, t_r, Fa_hat.copy(), metric)
        events.append(ev)
        if adapt and ev.reference is not ref:
            ref = ev.reference
            sim = rerun(ref)


def classify(scenario, sim=None, mode: str = "online", metric=(1.0, 1.0)) -> Classification:
    """Classify the scenario's actuator faults.

    Parameters
    ----------
    scenario : Scenario
    sim : Simulation, optional
        Online mode: the run whose fault estimates are used (simulated if omitted).
    mode : {"online", "offline"}
        ``"offline"``: the faults ``fa1, fa2`` are known from the start (Fig. 5).
        ``"online"``: faults are detected and estimated in the closed loop and
        classified at each replanning instant ``t_r`` from the reference state.
    metric : (w1, w2)
        Weights of the distance used to propose a new target for a severe fault.

    Returns
    -------
    Classification
        Online: the last event's classification (all faults known), with every
        event in ``events``; without a detected fault, ``"accommodable"`` with
        ``detected=False`` and ``T_min`` of the fault-free transfer.
    """
    if mode not in ("online", "offline"):
        raise ValueError(f"mode must be 'online' or 'offline', got {mode!r}")
    scenario.validate()
    if mode == "offline":
        return classify_offline(scenario, metric=metric)
    if sim is None:
        from .simulation import run_closed_loop, scenario_reference   # simulation imports us lazily
        sim = run_closed_loop(scenario, scenario_reference(scenario))
    if sim.classification is not None:                 # a replanned run carries its own
        return sim.classification
    events, _, _ = online_events(scenario, sim, adapt=False, metric=metric)
    return summarize(scenario, events, sim.ref_original)


def summarize(scenario, events: list, ref: Reference) -> Classification:
    """One Classification for a run: the last event's (all faults known) with
    ``events`` attached; without events, accommodable, ``detected=False``."""
    if not events:
        free = classify_offline(scenario, Fa=(0.0, 0.0))
        free.mode, free.detected, free.reference = "online", False, ref
        return free
    last = events[-1]
    last.events = events
    return last
