"""The closed loop's one seam for recursive fault estimators: a kind code and a packed state.

A recursive estimator (the EKF of :mod:`ftc_core.ekf`, an observer) keeps a state of its own,
updated once per sample from the measurement ``y_k`` and the input held over the last sample
``u_{k-1}``; from it the loop reads the fault estimates of (15) and the flat outputs'
derivatives ``F1', F2'`` of the tracking law. The compiled loop knows every such estimator
through two arguments only: its :class:`Kind` and its state packed into one float array
(``estimator.loop_state(x0, noise, body)``), on which :func:`recursive_step` runs one sample.

A new recursive estimator therefore needs no edit of the loop: a class with ``name``,
``noise_gain`` and ``loop_state``, a code in :class:`Kind`, its type in :data:`KINDS` and one
branch in :func:`recursive_step` (its compiled step on the packed state). A linear observer
needs not even that: a :class:`LinearEstimator` is data.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numba import njit

from .ekf import KalmanFaultEstimator, ekf_packed_step, pack_filter, unpack_filter
from .model import PAPER_BODY, RigidBody

N_INPUTS = 5                   # what a step reads: y1, y2, y3 at k and u1, u2 held over the last sample
N_OUTPUTS = 4                  # what it returns: f_hat_1, f_hat_2, F1', F2'


class Kind(IntEnum):
    """How the loop estimates the faults: by its FIR channels, or by one recursive estimator."""

    FIR = 0           # a FaultEstimator: the loop's own channels, no recursive state
    EKF = 1           # ftc_core.ekf.KalmanFaultEstimator
    LINEAR = 2        # LinearEstimator


@dataclass(frozen=True, eq=False)
class LinearEstimator:
    """A linear time-invariant recursive estimator, given as matrices.

    With ``z_k = (y1, y2, y3, u1_{k-1}, u2_{k-1})``, at each sample ``s_k = A s_{k-1} + B z_k``
    and ``(f_hat_1, f_hat_2, F1', F2') = C s_k + D z_k``, from ``s = start`` before the loop's
    pre-roll (a window of rest samples before ``t = 0``).

    Attributes
    ----------
    name : str
    A, B, C, D : arrays of shapes ``(n, n)``, ``(n, 5)``, ``(4, n)``, ``(4, 5)``; ``n >= 0``
    noise_gain : float
        Measurement noise of std ``sigma`` gives fault estimates of std ``M_i sigma noise_gain``
        (as :attr:`ftc_core.FaultEstimator.noise_gain`): the detection thresholds scale with it.
    start : (n,) array, optional
        The state before the pre-roll (zeros by default).
    """

    name: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    noise_gain: float
    start: np.ndarray | None = None

    def __post_init__(self):
        n = np.asarray(self.A).shape[0] if np.ndim(self.A) == 2 else -1
        shapes = {"A": (n, n), "B": (n, N_INPUTS), "C": (N_OUTPUTS, n), "D": (N_OUTPUTS, N_INPUTS),
                  "start": (n,)}
        for name, shape in shapes.items():
            value = np.zeros(max(n, 0)) if name == "start" and self.start is None else getattr(self, name)
            a = np.array(value, dtype=float)
            if a.shape != shape or not np.all(np.isfinite(a)):
                raise ValueError(f"{name} must be a finite array of shape {shape} (n = len(A)), "
                                 f"got shape {a.shape}")
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def loop_state(self, x0: np.ndarray, noise: float, body: RigidBody = PAPER_BODY) -> np.ndarray:
        """The packed state of :func:`linear_step`: ``n``, ``s``, ``A``, ``B``, ``C``, ``D`` (row by row),
        then room for the new ``s`` and the outputs."""
        n = len(self.start)
        return np.concatenate([[float(n)], self.start, self.A.ravel(), self.B.ravel(), self.C.ravel(),
                               self.D.ravel(), np.zeros(n + N_OUTPUTS)])


KINDS = {KalmanFaultEstimator: Kind.EKF, LinearEstimator: Kind.LINEAR}
"""The recursive estimator types by :class:`Kind` (a FIR ``FaultEstimator`` is :attr:`Kind.FIR`)."""


def kind_of(estimator) -> Kind:
    """The :class:`Kind` of a recursive ``estimator``; ``TypeError`` naming it for another type."""
    try:
        return KINDS[type(estimator)]
    except KeyError:
        raise TypeError(f"estimator must be a FaultEstimator or one of the recursive "
                        f"{tuple(t.__name__ for t in KINDS)}, got {type(estimator).__name__}") from None


@njit(cache=True, error_model="numpy")
def linear_step(state, y1: float, y2: float, y3: float, u1: float, u2: float) -> tuple:
    """One sample of a :class:`LinearEstimator` on its packed ``state`` (in place), indexed in the one
    array (views of it would cost a reference count each, per sample)."""
    n = int(state[0])
    s = 1
    A = s + n
    B = A + n * n
    C = B + n * N_INPUTS
    D = C + N_OUTPUTS * n
    new = D + N_OUTPUTS * N_INPUTS
    out = new + n
    z = (y1, y2, y3, u1, u2)
    _affine(state, A, s, n, B, z, new, n)                  # s_k = A s_{k-1} + B z_k
    state[s: s + n] = state[new: new + n]
    _affine(state, C, s, n, D, z, out, N_OUTPUTS)          # C s_k + D z_k
    return state[out], state[out + 1], state[out + 2], state[out + 3]


@njit(cache=True, error_model="numpy")
def _affine(state, M: int, s: int, n: int, N: int, z, out: int, rows: int) -> None:
    """``out = M s + N z`` in ``state``: ``M`` (rows x n), ``s`` (n), ``N`` (rows x 5) and ``out`` (rows)
    start at these offsets, row by row."""
    for r in range(rows):
        acc = 0.0
        for c in range(n):
            acc += state[M + n * r + c] * state[s + c]
        for c in range(N_INPUTS):
            acc += state[N + N_INPUTS * r + c] * z[c]
        state[out + r] = acc


@njit(cache=True, error_model="numpy")
def recursive_step(kind, mc, state, y1: float, y2: float, y3: float, u1: float, u2: float, Ts: float) -> tuple:
    """One sample of the recursive estimator of ``kind`` on its packed ``state`` (in place), with the
    measurement ``y`` and the input ``u`` held over the last sample: ``(f_hat_1, f_hat_2, F1', F2')``."""
    if kind == Kind.EKF:
        return ekf_packed_step(mc, state, y1, y2, y3, u1, u2, Ts)
    return linear_step(state, y1, y2, y3, u1, u2)


@njit(cache=True, error_model="numpy")
def recursive_record(kind, mc, state, y, u_prev, Ts: float, rest: int) -> np.ndarray:
    """Run the recursive estimator of ``kind`` over a record: ``(n, 2)`` fault estimates. ``rest``
    samples of ``(y[0], u_prev[0])`` first (the record taken at rest before it starts), then ``y[k]``
    with the input ``u_prev[k]`` held before it."""
    n = y.shape[0]
    fh = np.empty((n, 2))
    for k in range(-rest, n):
        i = max(k, 0)
        f1, f2, _, _ = recursive_step(kind, mc, state, y[i, 0], y[i, 1], y[i, 2], u_prev[i, 0], u_prev[i, 1], Ts)
        if k >= 0:
            fh[k, 0], fh[k, 1] = f1, f2
    return fh


def ekf_record(mc, y, u_prev, xh, P, Q, R, work, Ts: float, rest: int) -> np.ndarray:
    """Run the filter over a record, ``(n, 2)`` fault estimates: ``rest`` samples of
    ``(y[0], u_prev[0])`` first (the record taken at rest before it starts), then ``y[k]`` with
    the input ``u_prev[k]`` held before it; ``xh`` and ``P`` end at the last sample's.
    ``work``: :func:`~ftc_core.ekf.filter_workspace`. Here, not in :mod:`ftc_core.ekf`: the seam
    imports the filter's step, so the filter cannot import the seam (no import cycle)."""
    state = pack_filter(xh, P, Q, R, work)
    fh = recursive_record(Kind.EKF, mc, state, np.asarray(y, dtype=float), np.asarray(u_prev, dtype=float),
                          Ts, rest)
    unpack_filter(state, xh, P, work)
    return fh
