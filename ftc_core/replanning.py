"""Searches behind online replanning (paper, Section 6).

* :func:`postpone` -- the same path, slowed down after a C2 blend
  (:meth:`Reference.slowed`), with the earliest arrival that keeps ``u*`` inside
  the limits (dynamically severe faults);
* :func:`retarget` -- the reference re-aimed (:meth:`Reference.retargeted`) at the
  nearest target it can reach by a deadline, at its own pace or slowed down
  (severe faults during the transfer);
* :func:`min_remaining_time` -- the C2 quintic from a state to rest at a target
  with the smallest feasible duration (severe faults after the arrival, from rest);
* :func:`nearest_reachable` -- the nearest point of a reachable set, by rays.

All candidates are checked on the nominal inputs (7), (8) against shifted limits.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from .flatness import nominal_inputs, rest_u2, u1_nominal, u2_nominal
from .model import PAPER_BODY, RigidBody
from .reference import DEG, Reference, horner3, quintic_coefficients

REPLAN_MARGIN = 0.05     # adapted times 5 % above the fastest fit; new targets 5 % inside
N_CHECK = 160            # samples of a candidate quintic checked against the limits
N_T_GRID = 40            # remaining times tried (geometric grid) before bisection
BLEND_TIMES = (0.25, 0.5, 1.0)   # C2 blend durations tried when slowing down [s]
N_KAPPA = 24             # slow-down factors tried (from 1 down) before bisection


# --- feasibility of the C2 quintic from a moving state (online) ----------------------------

@njit(cache=True, error_model="numpy")
def _quintic_ok(mc, st, F1t, F2t, T, lo1, lo2, hi1, hi2):
    """Does the quintic from state ``st`` (2x3) to rest at the target in ``T`` keep ``u*`` inside?"""
    if not (lo1 <= 0.0 <= hi1) or F1t <= 0.0:
        return False
    Bt = rest_u2(mc, F1t, F2t)
    if Bt < lo2 or Bt > hi2:
        return False
    c = np.empty((1, 2, DEG + 1))
    c[0, 0] = quintic_coefficients(st[0, 0], st[0, 1], st[0, 2], F1t, T)
    c[0, 1] = quintic_coefficients(st[1, 0], st[1, 1], st[1, 2], F2t, T)
    for k in range(N_CHECK + 1):
        s = T * k / N_CHECK
        F1, dF1, _ = horner3(c, 0, 0, s)
        F2, dF2, ddF2 = horner3(c, 0, 1, s)
        if F1 <= 0.0:
            return False
        u1, u2 = u1_nominal(mc, F1, dF1, F2, dF2), u2_nominal(mc, F1, dF1, F2, dF2, ddF2)
        if u1 < lo1 or u1 > hi1 or u2 < lo2 or u2 > hi2:
            return False
    return True


@njit(cache=True, error_model="numpy")
def _min_remaining_one(mc, st, F1t, F2t, T_upper, lo1, lo2, hi1, hi2):
    at_rest = abs(st[0, 1]) + abs(st[0, 2]) + abs(st[1, 1]) + abs(st[1, 2]) < 1e-12
    if at_rest and abs(st[0, 0] - F1t) + abs(st[1, 0] - F2t) < 1e-12:
        Bt = rest_u2(mc, F1t, F2t)
        return 0.0 if (lo1 <= 0.0 <= hi1 and lo2 <= Bt <= hi2) else np.inf
    T_lo = T_upper * 1e-3
    prev = 0.0
    for j in range(N_T_GRID):
        T = T_lo * (T_upper / T_lo) ** (j / (N_T_GRID - 1))
        if _quintic_ok(mc, st, F1t, F2t, T, lo1, lo2, hi1, hi2):
            a, b = prev, T
            for _ in range(20):
                mid = 0.5 * (a + b)
                if mid > 0.0 and _quintic_ok(mc, st, F1t, F2t, mid, lo1, lo2, hi1, hi2):
                    b = mid
                else:
                    a = mid
            return b
        prev = T
    return np.inf


@njit(cache=True, parallel=True, nogil=True, error_model="numpy")
def _min_remaining(mc, st, F1t, F2t, T_upper, lo1, lo2, hi1, hi2):
    out = np.empty(F1t.size)
    for i in prange(F1t.size):
        out[i] = _min_remaining_one(mc, st, F1t[i], F2t[i], T_upper, lo1, lo2, hi1, hi2)
    return out


def min_remaining_time(state, F1_target, F2_target, u_min, u_max, T_upper: float,
                       body: RigidBody = PAPER_BODY) -> np.ndarray:
    """Smallest ``T`` in ``(0, T_upper]`` for which the C2 quintic from ``state``
    (``[[F1, F1', F1''], [F2, F2', F2'']]``) to rest at the target keeps ``u*`` in
    ``[u_min, u_max]`` (``inf`` if none; 0 if already resting at an admissible target).
    Broadcasts over the targets."""
    F1t, F2t = np.broadcast_arrays(np.asarray(F1_target, dtype=float), np.asarray(F2_target, dtype=float))
    out = _min_remaining(body.coef, np.asarray(state, dtype=float), np.ascontiguousarray(F1t).ravel(),
                         np.ascontiguousarray(F2t).ravel(), float(T_upper),
                         float(u_min[0]), float(u_min[1]), float(u_max[0]), float(u_max[1]))
    return out.reshape(F1t.shape)


# --- nearest reachable target -------------------------------------------------------------

def nearest_reachable(target, reachable, radius: float, weights=(1.0, 1.0), n_dir: int = 64, n_rad: int = 32):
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
    for d in np.argsort(first)[:3]:
        if first[d] == n_rad:
            continue
        a, b = (r[first[d] - 1] if first[d] > 0 else 0.0), r[first[d]]
        for _ in range(16):
            mid = 0.5 * (a + b)
            p = target + mid * dirs[d]
            if p[0] > 0 and reachable(np.array([p[0]]), np.array([p[1]]))[0]:
                b = mid
            else:
                a = mid
        if b < best_r:
            best_r, best = b, target + b * dirs[d]
    return best


# --- adapting a reference -----------------------------------------------------------------

def fits(ref: Reference, t_from: float, u_min, u_max, n: int = 400, body: RigidBody = PAPER_BODY) -> bool:
    """Does ``ref`` keep ``u*`` inside ``[u_min, u_max]`` from ``t_from`` on (rest included)?"""
    t = np.linspace(t_from, max(t_from, ref.arrival), n)
    R = ref(np.append(t, t[-1] + 1.0))
    if np.any(R[:, 0] <= 0):
        return False
    u1, u2 = nominal_inputs(R, body)
    return bool(np.all((u1 >= u_min[0]) & (u1 <= u_max[0]) & (u2 >= u_min[1]) & (u2 <= u_max[1])))


def slowest(ref: Reference, t_r: float, delta: float, deadline: float) -> float:
    """Slow-down factor with which :meth:`Reference.slowed` arrives exactly at ``deadline``:
    ``t_r + delta + (t_a - t_r - delta (1 + k) / 2) / k = deadline``."""
    k = (ref.arrival - t_r - 0.5 * delta) / max(deadline - t_r - 0.5 * delta, 1e-9)
    return float(min(1.0, max(1e-3, k)))


def _linear_family(ref: Reference, t_r: float, variant, n: int = 240):
    """Samples of ``variant(ref re-aimed at target + D)`` as ``Ra + D * Rb`` (the family
    is linear in the offset ``D``), on a grid from ``t_r`` to the arrival plus rest."""
    base = variant(ref)
    unit = variant(ref.retargeted(t_r, ref.target + 1.0))
    t = np.append(np.linspace(t_r, base.arrival, n), base.arrival + 1.0)
    Ra = base(t)
    return Ra, unit(t) - Ra


def retarget(ref: Reference, t_r: float, u_min, u_max, deadline: float, metric=(1.0, 1.0),
             body: RigidBody = PAPER_BODY):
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
            mc = body.coef
            with np.errstate(divide="ignore", invalid="ignore"):
                u1, u2 = u1_nominal(mc, F1t, dF1, F2t, dF2), u2_nominal(mc, F1t, dF1, F2t, dF2, ddF2)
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
    if fits(aimed, t_r, u_min, u_max, body=body):
        return aimed
    slowed = postpone(aimed, t_r, u_min, u_max, deadline, body)
    return aimed.slowed(t_r, k_min, delta) if slowed is None else slowed[2]


def postpone(ref: Reference, t_r: float, u_min, u_max, deadline: float, body: RigidBody = PAPER_BODY):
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
        slowed_fits = lambda k: fits(ref.slowed(t_r, k, delta), t_r, u_min, u_max, body=body)  # noqa: E731
        prev = None
        for k in np.linspace(1.0, k_min, N_KAPPA):
            if slowed_fits(k):
                if prev is not None:
                    a, b = k, prev                        # a fits, b does not
                    for _ in range(12):
                        mid = 0.5 * (a + b)
                        a, b = (mid, b) if slowed_fits(mid) else (a, mid)
                    k = a
                cand = ref.slowed(t_r, k, delta)
                if cand.arrival <= deadline + 1e-9 and (best is None or cand.arrival < best[2].arrival):
                    best = (k, delta, cand)
                break
            prev = k
    return best
