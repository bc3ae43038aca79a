"""Flat parametrization (3) and nominal inputs (7), (8)."""
import numpy as np
import pytest

from ftc_core.flatness import u1_nominal, u2_nominal, x2_from_flat
from ftc_core.model import PAPER_BODY
from ftc_core.plant import rhs
from ftc_core.reference import bezier_reference

P = PAPER_BODY.coef                     # the paper's coefficients of (2)

# a chosen point of the flat outputs: F1 = 2, F1' = 0.3, F2 = 1, F2' = 0.4, F2'' = 0.5
F1, dF1, F2, dF2, ddF2 = 2.0, 0.3, 1.0, 0.4, 0.5


def test_x2_hand_value():
    # x2 = 5.5 F2'/F1 = 5.5 * 0.4 / 2 = 1.1
    assert x2_from_flat(P, F1, dF2) == pytest.approx(1.1, abs=1e-15)


def test_u1_nominal_hand_value():
    # (7): u1* = 0.5*0.3 + 0.825*0.4*1/2 = 0.15 + 0.165 = 0.315
    assert u1_nominal(P, F1, dF1, F2, dF2) == pytest.approx(0.315, abs=1e-15)


def test_u2_nominal_hand_value():
    # (8): u2* = 2.2 (0.5*2 - 0.4*0.3)/2^2 - 0.05*2*1 = 2.2*0.88/4 - 0.1 = 0.384
    assert u2_nominal(P, F1, dF1, F2, dF2, ddF2) == pytest.approx(0.384, abs=1e-15)


def test_at_rest_u2_balances_gyroscopic_term():
    # rest (all derivatives 0): x2 = 0, u1* = 0, and 0.4 x2' = 0.05 F1 F2 + u2 = 0 needs u2* = -0.05 F1 F2 = -0.1
    assert u1_nominal(P, 1.0, 0.0, 2.0, 0.0) == 0.0
    assert u2_nominal(P, 1.0, 0.0, 2.0, 0.0, 0.0) == pytest.approx(-0.1, abs=1e-15)


def test_parametrization_inverts_the_plant():
    # plugging x2 and u* of (3) into the fault-free (2) must give x1' = F1' = 0.3, x3' = F2' = 0.4 and
    # x2' = d/dt(5.5 F2'/F1) = 5.5 (F2'' F1 - F2' F1')/F1^2 = 5.5*0.88/4 = 1.21
    x2 = x2_from_flat(P, F1, dF2)
    dx = rhs(P, F1, x2, F2, u1_nominal(P, F1, dF1, F2, dF2), u2_nominal(P, F1, dF1, F2, dF2, ddF2), 0.0, 0.0)
    assert dx == pytest.approx((0.3, 1.21, 0.4), abs=1e-14)


def test_broadcasts_over_arrays():
    F1s = np.array([2.0, 1.0])
    out = u2_nominal(P, F1s, np.array([dF1, 0.0]), np.array([F2, 2.0]), np.array([dF2, 0.0]), np.array([ddF2, 0.0]))
    assert out == pytest.approx([0.384, -0.1], abs=1e-15)
    assert x2_from_flat(P, F1s, np.array([dF2, 0.0])) == pytest.approx([1.1, 0.0])


@pytest.mark.parametrize("Tf, peak", [(6.0, 2.2 * 12 / 36 - 0.1), (7.0, 2.2 * 12 / 49 - 0.1)])
def test_u2_nominal_peaks_where_the_bezier_curvature_jumps(Tf, peak):
    # from rest at (1, 2) to (1.5, 3): at t_start+ F'' = 12 dF / Tf^2 and F' = 0, so (8) gives
    # u2* = 2.2 * 12 * 1 / Tf^2 / 1 - 0.05 * 1 * 2: 0.6333 for Tf = 6 (above S2 - eps2 = 0.55, even above S2 = 0.6),
    # 0.4388 for Tf = 7; this is the largest |u2*| of the transfer
    r = bezier_reference(1.0, Tf, (1.0, 2.0), (1.5, 3.0))(np.r_[1.0, np.linspace(0.0, 12.0, 12001)])
    u2 = u2_nominal(P, r[:, 0], r[:, 1], r[:, 3], r[:, 4], r[:, 5])
    assert u2[0] == pytest.approx(peak, abs=1e-12)
    assert np.max(np.abs(u2)) == pytest.approx(peak, abs=1e-12)
