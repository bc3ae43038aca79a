"""The extended Kalman filter on (2) augmented with the faults: linearisation, one step, tuning, closed loop."""
import numpy as np
import pytest
from scipy.signal import lti, step

from ftc_core import Scenario, estimate_faults, simulate
from ftc_core.ekf import HALF_RISE, KalmanFaultEstimator, ekf_step, filter_workspace, jacobian, kalman_estimator
from ftc_core.fault_estimation import fault_estimator
from ftc_core.model import PAPER_BODY
from ftc_core.plant import rhs
from ftc_core.recursive import ekf_record

P = PAPER_BODY.coef
TS, TW = 1e-3, 0.1


def test_jacobian_is_the_hand_linearisation():
    # (2) with M = (0.5, 0.4, 0.55), C = (-0.15, 0.05, 0.1) at x = (1, 0.2, 2):
    # x1' = (-0.15 x2 x3 + u1 + f1) / 0.5 -> d/dx2 = -0.15 * 2 / 0.5 = -0.6, d/dx3 = -0.15 * 0.2 / 0.5 = -0.06, d/df1 = 2
    # x2' = (0.05 x1 x3 + u2 + f2) / 0.4 -> d/dx1 = 0.05 * 2 / 0.4 = 0.25, d/dx3 = 0.05 * 1 / 0.4 = 0.125, d/df2 = 2.5
    # x3' = 0.1 x1 x2 / 0.55           -> d/dx1 = 0.1 * 0.2 / 0.55 = 0.02 / 0.55, d/dx2 = 0.1 / 0.55
    expected = np.zeros((5, 5))
    expected[0, 1:4] = -0.6, -0.06, 2.0
    expected[1, [0, 2, 4]] = 0.25, 0.125, 2.5
    expected[2, :2] = 0.02 / 0.55, 0.1 / 0.55
    np.testing.assert_allclose(jacobian(P, 1.0, 0.2, 2.0), expected, rtol=1e-14, atol=0)


def test_jacobian_matches_finite_differences_of_the_plant():
    x = np.array([1.3, -0.4, 2.2, 0.1, -0.3])
    u = (0.2, -0.1)

    def f(z):
        return np.array([*rhs(P, z[0], z[1], z[2], u[0], u[1], z[3], z[4]), 0.0, 0.0])

    h = 1e-6
    fd = np.column_stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(5)])
    np.testing.assert_allclose(jacobian(P, *x[:3]), fd, atol=1e-8)


def test_one_step_is_the_textbook_ekf():
    # predict with one Heun step of the plant and Phi = I + Ts A, correct with K = P H' (H P H' + R)^-1
    rng = np.random.default_rng(1)
    xh = np.array([1.2, 0.3, 2.1, 0.05, -0.02])
    G = rng.normal(size=(5, 5))
    P0 = G @ G.T * 1e-4 + 1e-5 * np.eye(5)
    Q, R = np.diag([0, 0, 0, 2e-7, 3e-7]), np.diag([3e-5, 4e-5, 5e-5])
    y, u = np.array([1.21, 0.29, 2.12]), np.array([0.1, -0.2])

    def f(x):
        return np.array([*rhs(P, *x[:3], *u, *x[3:]), 0.0, 0.0])

    pred = xh + TS / 2 * (f(xh) + f(xh + TS * f(xh)))
    Phi = np.eye(5) + TS * jacobian(P, *xh[:3])
    Pp = Phi @ P0 @ Phi.T + Q
    H = np.eye(3, 5)
    K = Pp @ H.T @ np.linalg.inv(H @ Pp @ H.T + R)
    x_expected, P_expected = pred + K @ (y - pred[:3]), (np.eye(5) - K @ H) @ Pp

    x1, P1 = xh.copy(), P0.copy()
    ekf_step(P, x1, P1, Q, R, filter_workspace(), *y, *u, TS)
    np.testing.assert_allclose(x1, x_expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(P1, P_expected, rtol=1e-9, atol=1e-18)
    assert np.array_equal(P1, P1.T)


def test_half_rise_of_the_butterworth_low_pass():
    # the fault estimate of one actuator follows the fault through w^2 / (s^2 + sqrt(2) w s + w^2)
    t, y = step(lti([1.0], [1.0, np.sqrt(2), 1.0]), T=np.array([0.0, HALF_RISE]))
    assert y[-1] == pytest.approx(0.5, abs=1e-9)


def test_tuning_is_set_from_the_noise_and_documented():
    est = kalman_estimator(TW, TS)
    assert isinstance(est, KalmanFaultEstimator) and fault_estimator("ekf", TW, TS) is est
    assert est.bandwidth == pytest.approx(2 * HALF_RISE / TW)                     # 28.67 rad/s
    Q, R = est.covariances(0.01, PAPER_BODY)
    sigma2 = 0.01**2 / 3                                                          # uniform +-0.01
    np.testing.assert_allclose(R, sigma2 * np.eye(3))
    q = sigma2 * TS * est.bandwidth**4                                            # q_i / M_i^2 = r omega^4
    np.testing.assert_allclose(np.diag(Q), [0, 0, 0, 0.25 * q * TS, 0.16 * q * TS])
    Q0, R0 = est.covariances(0.0, PAPER_BODY)                                     # noise-free: sigma = 1
    np.testing.assert_allclose(Q0 * sigma2, Q, rtol=1e-14)
    np.testing.assert_allclose(R0 * sigma2, R, rtol=1e-14)


def test_the_filter_does_not_depend_on_the_noise_level_it_is_tuned_for():
    # Q, R and the starting covariance scale together: the same gains, the same estimates
    sim = simulate(Scenario(estimator="ekf", T_end=8.0))
    est = kalman_estimator(TW, TS)
    u_prev = np.concatenate([sim.u[:1], sim.u[:-1]])
    out = []
    for noise in (0.0, 0.01, 0.3):
        xh, Pk, Q, R = est.start(sim.y[0], noise, PAPER_BODY)
        out.append(ekf_record(P, sim.y, u_prev, xh, Pk, Q, R, filter_workspace(), TS, 0))
    np.testing.assert_allclose(out[1], out[0], atol=1e-11)
    np.testing.assert_allclose(out[2], out[0], atol=1e-11)


def test_noise_free_steps_converge_to_the_faults():
    # the default faults (0.3 at 4 s, -0.2 at 10 s) without noise: before the first step only the Heun
    # prediction's O(Ts^3) error (during the transfer), then within 1e-4 (0.05 % of a step) from 0.5 s
    # after each step on; within 2 % of the step after 0.21 s
    sim = simulate(Scenario(estimator="ekf", noise=0.0))
    t, err = sim.t, np.abs(sim.fault_estimate - sim.fault)
    assert np.max(err[t < 4.0]) < 1e-7
    assert np.max(err[(t >= 4.5) & (t < 10.0)]) < 1e-4 and np.max(err[t >= 10.5]) < 1e-4
    assert np.max(err[(t >= 4.21) & (t < 10.0), 0]) < 0.02 * 0.3


@pytest.mark.parametrize("T_win", [0.05, 0.1, 0.2])
def test_half_of_a_step_after_half_a_window_like_the_kernel(T_win):
    sim = simulate(Scenario(estimator="ekf", noise=0.0, T_win=T_win))
    k = np.searchsorted(sim.t, 4.0)
    half = np.argmax(sim.fault_estimate[k:, 0] >= 0.15)
    assert half * TS == pytest.approx(T_win / 2, abs=2e-3)


def test_noise_gain_predicts_the_closed_loop_noise():
    # std(f_hat_i) = M_i sigma noise_gain (noise_gain 2.886, against 3.438 for eq. (1)), fault-free runs
    est = kalman_estimator(TW, TS)
    assert est.noise_gain == pytest.approx(2.886, abs=1e-3)
    predicted = np.array([0.5, 0.4]) * 0.01 / np.sqrt(3) * est.noise_gain
    for seed in range(3):
        sim = simulate(Scenario(estimator="ekf", fa1=0.0, fa2=0.0, seed=seed))
        np.testing.assert_allclose(np.std(sim.fault_estimate[sim.t > 0.5], axis=0), predicted, rtol=0.08)


def test_offline_filter_approaches_the_closed_loop():
    # estimate_faults starts at rest at y[0], the loop at the true rest state after a noisy pre-roll:
    # the difference decays with the filter (slowest through x3, which carries no fault)
    s = Scenario(estimator="ekf")
    sim = simulate(s)
    diff = np.max(np.abs(estimate_faults(sim.y, sim.u, s.T_win, s.Ts, "ekf") - sim.fault_estimate), axis=1)
    assert np.max(diff[sim.t >= 1.0]) < 2e-3
    assert np.max(diff[sim.t >= 15.0]) < 1e-5


def test_long_run_stays_consistent():
    # 300 s: no drift of the covariance; the estimate's noise stays as predicted
    s = Scenario(estimator="ekf", T_end=300.0, ta2=250.0)
    sim = simulate(s)
    late = sim.t > 260.0
    est = kalman_estimator(TW, TS)
    predicted = np.array([0.5, 0.4]) * 0.01 / np.sqrt(3) * est.noise_gain
    np.testing.assert_allclose(np.std(sim.fault_estimate[late] - sim.fault[late], axis=0), predicted, rtol=0.1)
    assert np.max(np.abs(sim.tracking_error[late])) < 0.01
