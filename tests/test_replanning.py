"""Online replanning (paper, Section 6): slowed, re-aimed and switched references."""
import numpy as np
import pytest

from ftc_core import Scenario, bezier_reference, simulate
from ftc_core.flatness import u1_nominal, u2_nominal
from ftc_core.model import PAPER_BODY

P = PAPER_BODY.coef

DYN = dict(F1_target=4.0, F2_target=2.0, fa1=-0.75, ta1=1.0, fa2=0.0)
SEV = dict(DYN, fa1=-0.8)


def _u(R):
    return np.stack([u1_nominal(P, R[:, 0], R[:, 1], R[:, 3], R[:, 4]),
                     u2_nominal(P, R[:, 0], R[:, 1], R[:, 3], R[:, 4], R[:, 5])], axis=1)


def test_slowed_with_kappa_one_is_the_same_reference():
    # the quintic Hermite blend reproduces the quartic exactly when nothing changes
    r = bezier_reference(1.0, 6.0, (1.0, 2.0), (4.0, 2.0))
    q = r.slowed(2.0, 1.0, 0.5)
    t = np.linspace(0, 9, 901)
    np.testing.assert_allclose(q(t), r(t), atol=1e-10)


def test_slowed_scales_u1_by_kappa_after_the_blend():
    # u1* = 0.5 F1' + 0.825 F2' F2 / F1 is linear in the derivatives: slowing by kappa scales it
    r = bezier_reference(1.0, 6.0, (1.0, 2.0), (4.0, 2.0))
    kappa, t_r, delta = 0.6, 2.0, 0.5
    q = r.slowed(t_r, kappa, delta)
    t1 = t_r + 0.5 * delta * (1 + kappa)
    s = np.linspace(t_r + delta, q.arrival, 50)
    tau = t1 + kappa * (s - t_r - delta)                 # original time
    np.testing.assert_allclose(_u(q(s))[:, 0], kappa * _u(r(tau))[:, 0], atol=1e-10)
    assert q.arrival == pytest.approx(t_r + delta + (7.0 - t1) / kappa)


def test_retargeted_is_c2_and_arrives_at_the_new_target():
    r = bezier_reference(1.0, 6.0, (1.0, 2.0), (4.0, 2.0))
    q = r.retargeted(3.0, (3.5, 1.5))
    np.testing.assert_allclose(q(3.0 - 1e-9), r(3.0 - 1e-9), atol=1e-7)
    np.testing.assert_allclose(q(3.0 + 1e-9), r(3.0 + 1e-9), atol=1e-7)
    np.testing.assert_allclose(q(7.0)[0], [3.5, 0, 0, 1.5, 0, 0], atol=1e-12)
    assert q.arrival == 7.0


@pytest.mark.parametrize("kw", [DYN, SEV])
def test_replanned_reference_is_c2_at_t_r(kw):
    sim = simulate(Scenario(**kw, replan=True))
    t_r = sim.classification.events[0].t_r
    before, after = sim.ref(t_r - 1e-9), sim.ref(t_r + 1e-9)
    np.testing.assert_allclose(after, before, atol=1e-6)        # F, F', F'' of both outputs
    np.testing.assert_allclose(_u(after), _u(before), atol=1e-6)  # so u* does not jump
    old = sim.ref_original
    t = np.linspace(0, t_r, 200)
    np.testing.assert_allclose(sim.ref(t), old(t), atol=1e-12)   # unchanged up to t_r


@pytest.mark.parametrize("kw", [DYN, SEV])
def test_replanning_keeps_the_free_inputs_off_the_saturation(kw):
    s = Scenario(**kw)
    plain = simulate(s)
    s.replan = True
    adapted = simulate(s)
    S = np.array([s.S1, s.S2])
    t_r = adapted.classification.events[0].t_r
    after = adapted.t > t_r + s.T_win
    hit_plain = np.mean(np.abs(plain.u_free[after, 0]) >= S[0])
    hit_adapted = np.mean(np.abs(adapted.u_free[after, 0]) >= S[0])
    assert hit_plain > 0.1                  # u1 is cut by the saturation without adaptation (Fig. 7)
    assert hit_adapted < 0.01               # with it, only rare noise peaks reach the limit
    assert adapted.status == "ok"
    target = adapted.classification.reference.target
    np.testing.assert_allclose(adapted.outputs[-1], target, atol=0.02)


def test_dynamically_severe_postpones_the_arrival():
    s = Scenario(**DYN, replan=True)
    sim = simulate(s)
    assert sim.replanned
    assert s.t_start + s.Tf < sim.ref.arrival <= s.t_start + s.Tf_max
    np.testing.assert_allclose(sim.ref.target, [4.0, 2.0])
    np.testing.assert_allclose(sim.reference_original[-1], [4.0, 2.0])


def test_accommodable_faults_keep_the_trajectory():
    sim = simulate(Scenario(replan=True))
    assert not sim.replanned
    assert sim.classification.fault_class == "accommodable"
    np.testing.assert_array_equal(sim.reference, sim.reference_original)
