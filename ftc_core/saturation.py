"""Saturation (4), (5) and the admissible interval of the nominal inputs (Section 5)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def sat(x: float, S: float) -> float:
    """Saturation function (4): clip ``x`` to ``[-S, S]``."""
    if x >= S:
        return S
    if x <= -S:
        return -S
    return x


def admissible_interval(S: np.ndarray, eps: np.ndarray, Fa: np.ndarray | None = None
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Interval the nominal inputs ``u_i*`` must stay in, per actuator.

    With security margins ``eps`` the interval is ``[-S + eps, S - eps]``
    (Section 3); a step fault of amplitude ``Fa`` shifts it by ``+Fa``
    (Section 5): ``[-S + Fa + eps, S + Fa - eps]``.

    Returns ``(u_min, u_max)`` as arrays of the broadcast shape.
    """
    S = np.asarray(S, dtype=float)
    eps = np.asarray(eps, dtype=float)
    Fa = np.zeros_like(S) if Fa is None else np.asarray(Fa, dtype=float)
    return -S + Fa + eps, S + Fa - eps
