"""Flatness-based tracking law (12)-(15)."""
import pytest

from ftc_core.control import tracking_law
from ftc_core.flatness import u1_nominal, u2_nominal, x2_from_flat
from ftc_core.model import PAPER_BODY
from ftc_core.plant import rhs

P = PAPER_BODY.coef                     # the paper's coefficients of (2)

K1, K2, K3 = 2.0, 4.0, 4.0


def test_tracking_law_hand_value():
    # F = (1, 2), F-hat' = (0.1, 0.2), reference F1* = 1.1, F1*' = 0.3, F2* = 2.05, F2*' = 0.25, F2*'' = 0.1:
    # v1 = 0.3 + 2*0.1 = 0.5; v2 = 0.1 + 4*0.05 + 4*0.05 = 0.5
    # u1' = 0.5*0.5 + 0.825*0.2*2/1 = 0.58; u2' = 2.2 (0.5*1 - 0.2*0.1)/1 - 0.05*1*2 = 0.956
    u1, u2 = tracking_law(P, 1.0, 2.0, 0.1, 0.2, 1.1, 0.3, 2.05, 0.25, 0.1, K1, K2, K3)
    assert (u1, u2) == pytest.approx((0.58, 0.956), abs=1e-14)


def test_on_the_reference_the_law_gives_the_nominal_inputs():
    # zero errors: v1 = F1*', v2 = F2*'', so (15) reduces to (7), (8)
    F1, dF1, F2, dF2, ddF2 = 1.3, 0.2, 2.4, -0.1, 0.3
    u = tracking_law(P, F1, F2, dF1, dF2, F1, dF1, F2, dF2, ddF2, K1, K2, K3)
    assert u == pytest.approx((u1_nominal(P, F1, dF1, F2, dF2), u2_nominal(P, F1, dF1, F2, dF2, ddF2)), abs=1e-15)


def test_law_linearizes_the_plant():
    # (12): with exact derivatives and x2 = 5.5 F2'/F1, the plant (2) gives F1' = v1 and
    # F2'' = (x1' x2 + x1 x2') / 5.5 = v2 (from 0.55 x3' = 0.1 x1 x2); hand values v1 = v2 = 0.5 as above
    F1, F2, dF2 = 1.0, 2.0, 0.2
    x2 = x2_from_flat(P, F1, dF2)
    u1, u2 = tracking_law(P, F1, F2, 0.5, dF2, 1.1, 0.3, 2.05, 0.25, 0.1, K1, K2, K3)
    dx1, dx2, dx3 = rhs(P, F1, x2, F2, u1, u2, 0.0, 0.0)
    assert dx1 == pytest.approx(0.5, abs=1e-14)              # F1' = v1
    assert dx3 == pytest.approx(dF2, abs=1e-14)              # consistent F2'
    assert (dx1 * x2 + F1 * dx2) / 5.5 == pytest.approx(0.5, abs=1e-14)    # F2'' = v2


def test_fault_compensation_cancels_a_known_fault():
    # (15): u' = law - f_hat; with f_hat = f the faulty plant sees law + f - f = law
    F1, F2, dF1, dF2 = 1.2, 2.1, 0.05, 0.1
    x2 = x2_from_flat(P, F1, dF2)
    u1, u2 = tracking_law(P, F1, F2, dF1, dF2, 1.25, 0.1, 2.0, 0.15, 0.0, K1, K2, K3)
    f1, f2 = 0.3, -0.2
    assert rhs(P, F1, x2, F2, u1 - f1, u2 - f2, f1, f2) == pytest.approx(rhs(P, F1, x2, F2, u1, u2, 0.0, 0.0), abs=1e-15)
