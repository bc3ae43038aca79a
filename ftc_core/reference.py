"""Reference trajectories of the flat outputs as piecewise polynomials.

* :class:`ReferenceFamily`: a rest-to-rest transfer shape ``p(tau)``; :data:`BEZIER`
  is the fourth-order Bezier polynomial (9) (:func:`bezier_reference`), :data:`QUINTIC`
  the C2 rest-to-rest quintic; :data:`FAMILIES` maps their names (``Scenario.family``);
* :func:`quintic_reference`: a C2 transition from any state to rest, used by
  online replanning (it continues the old reference with continuous
  ``F, F', F''``, so the nominal inputs (7), (8) do not jump);
* :meth:`Reference.then`: switch from one reference to another at ``t_r``.

A :class:`Reference` is evaluated with its first and second derivatives, so
the nominal inputs follow without numerical differentiation; the closed loop
evaluates it sample by sample in compiled code (:func:`evaluate_at`).
"""
from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np
from numba import njit

DEG = 5                                         # highest power stored per piece
BEZIER_SHAPE = np.array([0.0, 0.0, 6.0, -8.0, 3.0, 0.0])   # (9): p(tau) = tau^2 (6 - 8 tau + 3 tau^2)
SMOOTHERSTEP = np.array([0.0, 0.0, 0.0, 10.0, -15.0, 6.0])   # s(x) = 10 x^3 - 15 x^4 + 6 x^5
_BINOM = np.array([[comb(m, j) for j in range(DEG + 1)] for m in range(DEG + 1)], dtype=float)


def affine(c: np.ndarray, a: float, k: float) -> np.ndarray:
    """Ascending coefficients of ``P(a + k s)`` for ``P(x) = sum_m c[..., m] x^m`` (last axis)."""
    m = np.arange(DEG + 1)
    # (a + k s)^m = sum_j binom(m, j) a^(m - j) k^j s^j
    T = _BINOM * np.power(float(a), np.clip(m[:, None] - m[None, :], 0, None)) * float(k) ** m[None, :]
    return np.asarray(c, dtype=float) @ T


@njit(cache=True, error_model="numpy")
def horner3(coeffs, seg, j, s):
    """Polynomial evaluation shared by the references, the regions and the replanning: value, first and second derivative of ``sum_k coeffs[seg, j, k] s^k`` (k <= 5), as
    three independent sums over the powers of ``s`` (short dependency chains)."""
    c0, c1, c2 = coeffs[seg, j, 0], coeffs[seg, j, 1], coeffs[seg, j, 2]
    c3, c4, c5 = coeffs[seg, j, 3], coeffs[seg, j, 4], coeffs[seg, j, 5]
    s2 = s * s
    s3 = s2 * s
    return (c0 + c1 * s + c2 * s2 + c3 * s3 + (c4 + c5 * s) * s2 * s2,
            c1 + 2.0 * c2 * s + 3.0 * c3 * s2 + (4.0 * c4 + 5.0 * c5 * s) * s3,
            2.0 * c2 + 6.0 * c3 * s + (12.0 * c4 + 20.0 * c5 * s) * s2)


@njit(cache=True, error_model="numpy")
def evaluate_at(breaks, coeffs, t, seg):
    """Evaluate a piecewise polynomial at ``t``, searching forward from piece ``seg``.

    Returns ``(seg, F1, F1', F1'', F2, F2', F2'')``; before ``breaks[0]`` and after
    ``breaks[-1]`` the reference rests at its first / last value.
    """
    m = coeffs.shape[0]
    if t < breaks[0]:
        return (seg, coeffs[0, 0, 0], 0.0, 0.0, coeffs[0, 1, 0], 0.0, 0.0)
    while seg < m - 1 and t >= breaks[seg + 1]:
        seg += 1
    s = min(t, breaks[seg + 1]) - breaks[seg]
    a, da, dda = horner3(coeffs, seg, 0, s)
    b, db, ddb = horner3(coeffs, seg, 1, s)
    if t > breaks[m]:                                         # rest after the last piece
        return (seg, a, 0.0, 0.0, b, 0.0, 0.0)
    return (seg, a, da, dda, b, db, ddb)


@njit(cache=True, error_model="numpy")
def _evaluate(breaks, coeffs, t):
    out = np.empty((t.size, 6))
    seg = 0
    for k in range(t.size):
        if k > 0 and t[k] < t[k - 1]:
            seg = 0
        seg, out[k, 0], out[k, 1], out[k, 2], out[k, 3], out[k, 4], out[k, 5] = \
            evaluate_at(breaks, coeffs, t[k], seg)
    return out


@dataclass(frozen=True)
class Reference:
    """Piecewise-polynomial reference ``(F1*, F2*)``.

    Attributes
    ----------
    breaks : (m + 1,) array
        Increasing piece boundaries [s].
    coeffs : (m, 2, 6) array
        ``coeffs[i, j]`` are the ascending coefficients of output ``F_{j+1}`` in
        the local time ``s = t - breaks[i]`` on ``[breaks[i], breaks[i+1]]``.
    """

    breaks: np.ndarray
    coeffs: np.ndarray

    def __call__(self, t) -> np.ndarray:
        """Columns ``F1*, F1*', F1*'', F2*, F2*', F2*''`` at the times ``t``, shape ``(len(t), 6)``."""
        return _evaluate(self.breaks, self.coeffs, np.atleast_1d(np.asarray(t, dtype=float)))

    @property
    def start(self) -> np.ndarray:
        """``(F1*, F2*)`` before the first piece."""
        return self.coeffs[0, :, 0].copy()

    @property
    def target(self) -> np.ndarray:
        """``(F1*, F2*)`` after the last piece (the stationary end point)."""
        return self(self.breaks[-1])[0, [0, 3]]

    @property
    def arrival(self) -> float:
        """Time the reference comes to rest at :attr:`target` [s]."""
        return float(self.breaks[-1])

    def state(self, t: float) -> np.ndarray:
        """``[[F1, F1', F1''], [F2, F2', F2'']]`` at ``t``."""
        return self(t)[0].reshape(2, 3)

    def slowed(self, t_r: float, kappa: float, delta: float) -> "Reference":
        """This reference with its remainder after ``t_r`` run ``kappa`` times as fast.

        The same path is kept (same target) and the arrival is postponed: on
        ``[t_r, t_r + delta]`` a quintic Hermite piece blends C2 from the state at
        ``t_r`` into the slowed reference (``F' -> kappa F'``, ``F'' -> kappa^2 F''``),
        which then continues the remaining pieces in the time ``t' = t_r + delta +
        (t - t1) / kappa`` with ``t1 = t_r + delta (1 + kappa) / 2``. Since ``u1*`` is
        linear in the derivatives, slowing down scales it by ``kappa``.
        """
        if not 0.0 < kappa <= 1.0 or not delta > 0.0:
            raise ValueError(f"kappa must be in (0, 1] and delta > 0, got kappa={kappa}, delta={delta}")
        t1 = t_r + 0.5 * delta * (1.0 + kappa)
        S0, S1 = self.state(t_r), self.state(t1) * np.array([1.0, kappa, kappa**2])
        blend = np.empty((1, 2, DEG + 1))
        for j in range(2):
            blend[0, j] = quintic_coefficients(S0[j, 0], S0[j, 1], S0[j, 2], S1[j, 0], delta, S1[j, 1], S1[j, 2])
        breaks, pieces = [t_r, t_r + delta], [blend]
        for i in range(len(self.coeffs)):
            b0, b1 = self.breaks[i], self.breaks[i + 1]
            if b1 <= t1:
                continue
            a = max(b0, t1)
            local = affine(self.coeffs[i], a - b0, kappa)[None]   # P(a - b0 + kappa s), new local s
            breaks.append(t_r + delta + (b1 - t1) / kappa)
            pieces.append(local)
        return self.then(t_r, Reference(np.array(breaks), np.concatenate(pieces, axis=0)))

    def retargeted(self, t_r: float, target) -> "Reference":
        """This reference re-aimed at ``target`` from ``t_r`` on, arrival unchanged.

        ``F(t) + (target - F(t_a)) * s((t - t_r) / (t_a - t_r))`` with the
        smootherstep ``s(x) = 10 x^3 - 15 x^4 + 6 x^5`` (``s, s', s''`` vanish at
        0, so ``F, F', F''`` stay continuous at ``t_r``; rest at the new target
        at the arrival ``t_a``). Pieces stay of degree 5. Requires ``t_r < t_a``.
        """
        t_a = self.arrival
        if not t_r < t_a:
            raise ValueError(f"t_r must be before the arrival {t_a:g}, got {t_r:g}")
        offset = np.asarray(target, dtype=float) - self.target
        tail = self.after(t_r)
        coeffs = tail.coeffs.copy()
        for i, b0 in enumerate(tail.breaks[:-1]):
            sx = affine(SMOOTHERSTEP, (b0 - t_r) / (t_a - t_r), 1.0 / (t_a - t_r))
            coeffs[i] += offset[:, None] * sx
        return self.then(t_r, Reference(tail.breaks, coeffs))

    def after(self, t_r: float) -> "Reference":
        """The pieces of this reference from ``t_r`` on, the first one starting at ``t_r``
        (``t_r`` before the arrival)."""
        i = max(0, int(np.searchsorted(self.breaks, t_r, side="right")) - 1)
        first = affine(self.coeffs[i], t_r - self.breaks[i], 1.0)[None]   # P(s + t_r - b_i)
        return Reference(np.concatenate([[t_r], self.breaks[i + 1:]]),
                         np.concatenate([first, self.coeffs[i + 1:]], axis=0))

    def then(self, t_r: float, other: "Reference") -> "Reference":
        """This reference until ``t_r``, then ``other``, which must begin at ``t_r``."""
        if not np.isclose(other.breaks[0], t_r):
            raise ValueError(f"other must begin at t_r={t_r:g}, begins at {other.breaks[0]:g}")
        n_keep = int(np.searchsorted(self.breaks, t_r, side="left"))   # breaks before t_r
        if n_keep == 0:
            return other
        m = len(self.coeffs)
        pieces = [self.coeffs[: min(n_keep, m)]]
        if n_keep > m:                                # t_r after the arrival: rest until t_r
            pieces.append(_rest_piece(self.target))
        return Reference(np.concatenate([self.breaks[:n_keep], other.breaks]),
                         np.concatenate(pieces + [other.coeffs], axis=0))


def _rest_piece(F: np.ndarray) -> np.ndarray:
    c = np.zeros((1, 2, DEG + 1))
    c[0, :, 0] = F
    return c


@dataclass(frozen=True, eq=False)
class ReferenceFamily:
    """A family of rest-to-rest transfers ``F*(t) = F(0) + (F(T_f) - F(0)) p(tau)``,
    ``tau = (t - t_start) / T_f``, at rest before ``t_start`` and after ``t_start + T_f``.

    Attributes
    ----------
    name : str
        Key in :data:`FAMILIES` (the values of ``Scenario.family``).
    shape : (6,) array
        Ascending coefficients of ``p``, degree <= 5, with ``p(0) = 0``, ``p(1) = 1`` and
        ``p'(0) = p'(1) = 0`` (rest at both ends). :func:`ftc_core.min_transfer_time`
        needs nothing else of a family.
    description : str
    """

    name: str
    shape: np.ndarray
    description: str = ""

    def __post_init__(self):
        c = np.asarray(self.shape, dtype=float)
        if c.shape != (DEG + 1,):
            raise ValueError(f"shape must have {DEG + 1} coefficients, got {c.shape}")
        p0, dp0, _ = horner3(c.reshape(1, 1, -1), 0, 0, 0.0)
        p1, dp1, _ = horner3(c.reshape(1, 1, -1), 0, 0, 1.0)
        if not np.allclose([p0, p1, dp0, dp1], [0.0, 1.0, 0.0, 0.0], atol=1e-12):
            raise ValueError(f"shape must have p(0) = 0, p(1) = 1, p'(0) = p'(1) = 0, "
                             f"got {p0:g}, {p1:g}, {dp0:g}, {dp1:g}")
        c.setflags(write=False)
        object.__setattr__(self, "shape", c)

    def __call__(self, t_start: float, Tf: float, start, target) -> "Reference":
        """The transfer from rest at ``start = (F1, F2)`` at ``t_start`` to rest at ``target``
        at ``t_start + Tf``, for both flat outputs."""
        start, target = np.asarray(start, dtype=float), np.asarray(target, dtype=float)
        c = np.zeros((1, 2, DEG + 1))
        with np.errstate(over="ignore", invalid="ignore"):       # a tiny Tf: the loop reports the divergence
            scale = Tf ** -np.arange(DEG + 1.0)                   # tau^k = s^k / Tf^k
            for j in range(2):
                c[0, j] = (target[j] - start[j]) * self.shape * scale
        c[0, :, 0] = start
        return Reference(np.array([t_start, t_start + Tf], dtype=float), c)


BEZIER = ReferenceFamily("bezier", BEZIER_SHAPE, "fourth-order Bezier polynomial (9): "
                         "tau^2 (6 - 8 tau + 3 tau^2); F*'' jumps at t_start, so u2* does too")
QUINTIC = ReferenceFamily("quintic", SMOOTHERSTEP, "C2 quintic 10 tau^3 - 15 tau^4 + 6 tau^5: "
                          "F, F', F'' continuous, so u* does not jump")
FAMILIES = {f.name: f for f in (BEZIER, QUINTIC)}


def family_of(family: ReferenceFamily | str) -> ReferenceFamily:
    """``family`` itself, or the family of that name in :data:`FAMILIES`; else an error naming ``family``."""
    if isinstance(family, ReferenceFamily):
        return family
    if isinstance(family, str) and family in FAMILIES:
        return FAMILIES[family]
    raise ValueError(f"family must be a ReferenceFamily or one of {tuple(FAMILIES)}, got {family!r:.80}")


def bezier_reference(t_start: float, Tf: float, start, target) -> Reference:
    """Rest-to-rest Bezier reference (9) for both flat outputs (:data:`BEZIER`).

    ``F_i*(t) = F_i(0) + (F_i(Tf) - F_i(0)) tau^2 (6 - 8 tau + 3 tau^2)`` with
    ``tau = (t - t_start) / Tf``; at rest before ``t_start`` and after ``t_start + Tf``.
    ``F*''`` jumps at ``t_start`` (``p''(0) = 12``), so ``u2*`` does too.
    """
    return BEZIER(t_start, Tf, start, target)


@njit(cache=True, error_model="numpy")
def quintic_coefficients(F0: float, dF0: float, ddF0: float, F_end: float, T: float,
                         dF_end: float = 0.0, ddF_end: float = 0.0) -> np.ndarray:
    """Ascending coefficients of the quintic Hermite polynomial on ``[0, T]`` with
    ``F, F', F''`` equal to ``(F0, dF0, ddF0)`` at 0 and ``(F_end, dF_end, ddF_end)``
    at ``T`` (default: rest at the end)."""
    h, v0, v1, a0, a1 = F_end - F0, dF0, dF_end, ddF0, ddF_end
    c = np.empty(DEG + 1)
    c[0], c[1], c[2] = F0, v0, 0.5 * a0
    c[3] = (20.0 * h - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T * T) / (2.0 * T**3)
    c[4] = (-30.0 * h + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T * T) / (2.0 * T**4)
    c[5] = (12.0 * h - 6.0 * (v1 + v0) * T + (a1 - a0) * T * T) / (2.0 * T**5)
    return c


def quintic_reference(t0: float, T: float, state0, target) -> Reference:
    """C2 transition from ``state0 = [[F1, F1', F1''], [F2, F2', F2'']]`` at ``t0`` to
    rest at ``target = (F1, F2)`` at ``t0 + T``."""
    state0 = np.asarray(state0, dtype=float)
    c = np.zeros((1, 2, DEG + 1))
    for j in range(2):
        c[0, j] = quintic_coefficients(state0[j, 0], state0[j, 1], state0[j, 2], float(target[j]), float(T))
    return Reference(np.array([t0, t0 + T], dtype=float), c)
