"""The plant model: every coefficient of (3), (7), (8) derived from the inertias of (2)."""
import numpy as np
import pytest

from ftc_core import PAPER_BODY, RigidBody, Scenario, follow, min_transfer_time
from ftc_core.model import C2, K_U1, K_U2, K_X2, M1
from ftc_core.simulation import scenario_reference


def test_paper_coefficients_follow_from_the_inertias():
    # (3): 5.5 = M3/C3 = 0.55/0.1; (7): 0.825 = -C1 M3/C3 = 0.15*5.5; (8): 2.2 = M2 M3/C3 = 0.4*5.5, 0.05 = C2
    c = PAPER_BODY.coef
    assert c[K_X2] == pytest.approx(5.5, abs=1e-15)
    assert c[K_U1] == pytest.approx(0.825, abs=1e-15)
    assert c[K_U2] == pytest.approx(2.2, abs=1e-15)
    assert (c[M1], c[C2]) == (0.5, 0.05)


def test_coefficients_are_read_only():
    with pytest.raises(ValueError):
        PAPER_BODY.coef[0] = 1.0


@pytest.mark.parametrize("M, C, match", [((0.5, 0.0, 0.55), (-0.15, 0.05, 0.1), "nonzero"),
                                         ((0.5, 0.4, 0.55), (-0.15, 0.05, 0.0), "C3"),
                                         ((0.5, 0.4), (-0.15, 0.05, 0.1), "3 entries"),
                                         ((0.5, np.nan, 0.55), (-0.15, 0.05, 0.1), "finite")])
def test_invalid_bodies_are_rejected(M, C, match):
    with pytest.raises(ValueError, match=match):
        RigidBody(M, C)


def test_another_body_changes_regions_and_loop_consistently():
    # doubling M1 doubles u1* = M1 F1' + ...: where u1 binds, T_min = C/hi1 grows accordingly; the loop
    # built on that body still tracks (the controller uses the same model as the plant)
    heavy = RigidBody(M=(1.0, 0.4, 0.55))
    lo, hi = (-1.0, -0.6), (1.0, 0.6)
    # (1, 2) -> (3, 2): dF2 = 0, so u1* = M1 p' dF1 / Tf with max p' = 16/9: T_min = M1 * 2 * 16/9
    assert min_transfer_time((1, 2), 3.0, 2.0, lo, hi) == pytest.approx(0.5 * 2 * 16 / 9, rel=1e-6)
    assert min_transfer_time((1, 2), 3.0, 2.0, lo, hi, body=heavy) == pytest.approx(2 * 16 / 9, rel=1e-6)
    s = Scenario(fa1=0.0, fa2=0.0, noise=0.0)
    sim = follow(s, scenario_reference(s), body=heavy)
    assert sim.status == "ok"
    assert np.max(np.abs(sim.tracking_error[-1000:])) < 1e-3
