"""Flat parametrization (3) and the nominal inputs (7), (8).

All functions broadcast over NumPy arrays and are also callable from numba
code (they are plain arithmetic).
"""
from __future__ import annotations

from numba import njit


@njit(cache=True, error_model="numpy")
def x2_from_flat(F1, dF2):
    """(3), first line: ``x2 = 5.5 F2' / F1``."""
    return 5.5 * dF2 / F1


@njit(cache=True, error_model="numpy")
def u1_nominal(F1, dF1, F2, dF2):
    """(7): ``u1* = 0.5 F1*' + 0.825 F2*' F2* / F1*``."""
    return 0.5 * dF1 + 0.825 * dF2 * F2 * (1.0 / F1)


@njit(cache=True, error_model="numpy")
def u2_nominal(F1, dF1, F2, dF2, ddF2):
    """(8): ``u2* = 2.2 (F2*'' F1* - F2*' F1*') / F1*^2 - 0.05 F1* F2*``."""
    iF1 = 1.0 / F1
    return 2.2 * (ddF2 * F1 - dF2 * dF1) * iF1 * iF1 - 0.05 * F1 * F2
