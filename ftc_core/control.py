"""Flatness-based tracking law (12)-(15) with fault compensation."""
from __future__ import annotations

from numba import njit

from .flatness import u1_nominal, u2_nominal


@njit(cache=True, error_model="numpy")
def tracking_law(mc, F1, F2, dF1_hat, dF2_hat, F1r, dF1r, F2r, dF2r, ddF2r, K1, K2, K3):
    """Free inputs of (15) before fault compensation.

    Parameters are the model's coefficients ``mc``, the measured flat outputs
    ``F1, F2``, their algebraic derivative estimates, the reference ``F1*, F1*',
    F2*, F2*', F2*''`` and the gains. With (12), ``F1' = v1`` and ``F2'' = v2``, the
    loop is linear and decoupled: ``e1' = -K1 e1`` and ``e2'' + K2 e2' + K3 e2 = 0``.

    Returns ``(u1', u2')`` without the ``- f_hat`` terms, which the caller subtracts.
    """
    v1 = dF1r + K1 * (F1r - F1)                                   # (13)
    v2 = ddF2r + K2 * (dF2r - dF2_hat) + K3 * (F2r - F2)          # (14), F2' estimated
    # (15) is the parametrization (3) with F1' -> v1 in u1 and F2'' -> v2 in u2
    return (u1_nominal(mc, F1, v1, F2, dF2_hat),
            u2_nominal(mc, F1, dF1_hat, F2, dF2_hat, v2))
