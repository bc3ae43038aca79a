"""Flat parametrization (3) and the nominal inputs (7), (8).

The first argument ``mc`` is the model's coefficient array
(:attr:`ftc_core.model.RigidBody.coef`). All functions broadcast over NumPy
arrays and are also callable from numba code (they are plain arithmetic).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .model import C2, K_U1, K_U2, K_X2, M1, PAPER_BODY, RigidBody


@njit(cache=True, error_model="numpy")
def x2_from_flat(mc, F1, dF2):
    """(3), first line: ``x2 = (M3/C3) F2' / F1`` (the paper's ``5.5 F2' / F1``)."""
    return mc[K_X2] * dF2 / F1


@njit(cache=True, error_model="numpy")
def u1_nominal(mc, F1, dF1, F2, dF2):
    """(7): ``u1* = M1 F1*' - C1 (M3/C3) F2*' F2* / F1*`` (the paper's ``0.5 F1*' + 0.825 F2*' F2* / F1*``)."""
    return mc[M1] * dF1 + mc[K_U1] * dF2 * F2 * (1.0 / F1)


@njit(cache=True, error_model="numpy")
def u2_nominal(mc, F1, dF1, F2, dF2, ddF2):
    """(8): ``u2* = M2 (M3/C3) (F2*'' F1* - F2*' F1*') / F1*^2 - C2 F1* F2*``
    (the paper's ``2.2 (...) / F1*^2 - 0.05 F1* F2*``)."""
    iF1 = 1.0 / F1
    return mc[K_U2] * (ddF2 * F1 - dF2 * dF1) * iF1 * iF1 - mc[C2] * F1 * F2


@njit(cache=True, error_model="numpy")
def rest_u2(mc, F1, F2):
    """``u2*`` at rest, ``-C2 F1 F2`` (the ``B`` of the reachable regions; ``u1*`` at rest is 0)."""
    return -mc[C2] * F1 * F2


def nominal_inputs(R: np.ndarray, body: RigidBody = PAPER_BODY) -> tuple[np.ndarray, np.ndarray]:
    """(7), (8) along reference samples ``R = ref(t)`` (columns ``F1, F1', F1'', F2, F2', F2''``)."""
    mc = body.coef
    with np.errstate(divide="ignore", invalid="ignore"):
        return (u1_nominal(mc, R[..., 0], R[..., 1], R[..., 3], R[..., 4]),
                u2_nominal(mc, R[..., 0], R[..., 1], R[..., 3], R[..., 4], R[..., 5]))
