"""The loop's seam for recursive estimators (ftc_core.recursive): kinds, LinearEstimator, its packed state and steps."""
import numpy as np
import pytest

from ftc_core import PAPER_BODY, Scenario, estimate_faults, simulate
from ftc_core.recursive import (KINDS, Kind, LinearEstimator, kind_of, linear_step, recursive_record,
                                recursive_step)


def _toy(Ts: float):
    """A recursive toy through the seam: s_k = (y1_k, y1_{k-1}); f_hat_1 = u1_{k-1} / 2, f_hat_2 = 0,
    F1' = (y1_k - y1_{k-1}) / Ts (a backward difference), F2' = 0."""
    A = np.array([[0.0, 0.0], [1.0, 0.0]])
    B = np.zeros((2, 5))
    B[0, 0] = 1.0
    C = np.zeros((4, 2))
    C[2] = 1.0 / Ts, -1.0 / Ts
    D = np.zeros((4, 5))
    D[0, 3] = 0.5
    return LinearEstimator("toy", A, B, C, D, noise_gain=1.0)


def _scalar():
    """n = 1: s_k = s_{k-1} / 2 + y1 + 2 y2; outputs (s, 2 s, u1, -u2); s = 4 before the first step."""
    D = np.zeros((4, 5))
    D[2, 3], D[3, 4] = 1.0, -1.0
    return LinearEstimator("scalar", [[0.5]], [[1.0, 2.0, 0.0, 0.0, 0.0]], [[1.0], [2.0], [0.0], [0.0]], D,
                           noise_gain=1.0, start=[4.0])


def test_the_kinds_are_the_codes_the_compiled_loop_compares():
    from ftc_core.ekf import KalmanFaultEstimator

    assert [(k.name, int(k)) for k in Kind] == [("FIR", 0), ("EKF", 1), ("LINEAR", 2)]
    assert KINDS == {KalmanFaultEstimator: Kind.EKF, LinearEstimator: Kind.LINEAR}


def test_kind_of_a_recursive_estimator_and_an_error_naming_another():
    from ftc_core.fault_estimation import fault_estimator

    assert kind_of(fault_estimator("ekf", 0.1, 1e-3)) is Kind.EKF
    assert kind_of(_toy(1e-3)) is Kind.LINEAR
    with pytest.raises(TypeError, match=r"^estimator must be a FaultEstimator or one of the recursive "
                                        r"\('KalmanFaultEstimator', 'LinearEstimator'\), got FaultEstimator$"):
        kind_of(fault_estimator("kernel", 0.1, 1e-3))


def test_the_packed_state_is_n_s_and_the_matrices_row_by_row_then_room_for_the_step():
    est = _scalar()
    D = np.zeros(20)
    D[2 * 5 + 3], D[3 * 5 + 4] = 1.0, -1.0
    expected = np.concatenate([[1.0, 4.0, 0.5], [1.0, 2.0, 0, 0, 0], [1.0, 2.0, 0, 0], D, np.zeros(1 + 4)])
    state = est.loop_state(np.zeros(3), 0.01)
    assert state.shape == (37,) and np.array_equal(state, expected)
    assert np.array_equal(est.loop_state(np.ones(3), 0.5, PAPER_BODY), expected)   # data: no x0, noise or body


def test_linear_step_updates_the_state_in_place_and_returns_the_outputs():
    # by hand: s = 4 / 2 + 1 + 2 * 1 = 5, outputs (5, 10, u1 = 3, -u2 = -5); then s = 5 / 2 + 3 = 5.5
    state = _scalar().loop_state(np.zeros(3), 0.0)
    assert linear_step(state, 1.0, 1.0, 9.0, 3.0, 5.0) == (5.0, 10.0, 3.0, -5.0)
    assert state[1] == 5.0
    assert linear_step(state, 1.0, 1.0, 9.0, 3.0, 5.0) == (5.5, 11.0, 3.0, -5.0)


def test_a_linear_estimator_without_state_is_a_feedthrough():
    # n = 0: the outputs are D z only, (y3 + u1, 0, 0, 2 y1)
    D = np.zeros((4, 5))
    D[0, 2], D[0, 3], D[3, 0] = 1.0, 1.0, 2.0
    est = LinearEstimator("direct", np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((4, 0)), D, noise_gain=1.0)
    state = est.loop_state(np.zeros(3), 0.0)
    assert len(state) == 1 + 20 + 4 and est.start.shape == (0,)
    assert linear_step(state, 3.0, 0.0, 5.0, 7.0, 0.0) == (12.0, 0.0, 0.0, 6.0)


def test_recursive_step_runs_the_step_of_its_kind():
    from ftc_core.ekf import ekf_packed_step
    from ftc_core.fault_estimation import fault_estimator

    mc, z = PAPER_BODY.coef, (1.1, 0.2, 2.05, 0.3, -0.1)
    linear = _scalar().loop_state(np.zeros(3), 0.0)
    assert recursive_step(int(Kind.LINEAR), mc, linear, *z, 1e-3) == (3.5, 7.0, 0.3, 0.1)   # 2 + 1.1 + 0.4
    ekf = fault_estimator("ekf", 0.1, 1e-3)
    a, b = ekf.loop_state(np.array([1.0, 0.2, 2.0]), 0.01), ekf.loop_state(np.array([1.0, 0.2, 2.0]), 0.01)
    assert recursive_step(int(Kind.EKF), mc, a, *z, 1e-3) == ekf_packed_step(mc, b, *z, 1e-3)
    assert np.array_equal(a, b)


def test_recursive_record_runs_the_rest_samples_first_then_the_record():
    # an accumulator s_k = s_{k-1} + y1, f_hat_1 = s, f_hat_2 = u1 held: two rest samples of y1 = 1 give s = 2,
    # then y1 = 1, 2, 3 give f_hat_1 = 3, 5, 8
    D = np.zeros((4, 5))
    D[1, 3] = 1.0
    acc = LinearEstimator("sum", [[1.0]], [[1.0, 0, 0, 0, 0]], [[1.0], [0], [0], [0]], D, noise_gain=1.0)
    y = np.array([[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]])
    u_prev = np.array([[7.0, 0], [8.0, 0], [9.0, 0]])
    fh = recursive_record(int(Kind.LINEAR), PAPER_BODY.coef, acc.loop_state(y[0], 0.0), y, u_prev, 1e-3, 2)
    assert fh.tolist() == [[3.0, 7.0], [5.0, 8.0], [8.0, 9.0]]
    fh = recursive_record(int(Kind.LINEAR), PAPER_BODY.coef, acc.loop_state(y[0], 0.0), y, u_prev, 1e-3, 0)
    assert fh[:, 0].tolist() == [1.0, 3.0, 6.0]


def test_a_toy_recursive_estimator_through_the_seam():
    # hand-derived: the loop reads (f_hat, F1', F2') of the toy's step on its packed state, with the input
    # held over the last sample, and applies (15) to them
    from ftc_core import EstimatorForm
    from ftc_core.control import tracking_law

    toy = EstimatorForm("toy", lambda T_win, Ts: _toy(Ts))
    s = Scenario(noise=0.0, T_end=3.0, t_start=0.5, Tf=2.0, ta1=1.0, fa1=0.2, fa2=0.0)
    sim = simulate(s, estimator=toy)
    assert sim.status == "ok" and len(sim.t) == 3001 and sim.scenario.estimator == "toy"
    u_prev = np.concatenate([[[0.0, sim.u[0, 1]]], sim.u[:-1]])   # at k = 0 the rest input, u1 = 0
    assert np.array_equal(sim.fault_estimate[:, 0], 0.5 * u_prev[:, 0]) and not np.any(sim.fault_estimate[:, 1])
    y_prev = np.concatenate([[s.F1_start], sim.y[:-1, 0]])         # the pre-roll rests at the start
    np.testing.assert_allclose(sim.derivative_estimate[:, 0], (sim.y[:, 0] - y_prev) / s.Ts, rtol=1e-9, atol=1e-9)
    assert not np.any(sim.derivative_estimate[:, 1])
    r = sim.ref(sim.t)
    law = np.array([tracking_law(PAPER_BODY.coef, sim.y[k, 0], sim.y[k, 2], sim.derivative_estimate[k, 0], 0.0,
                                 r[k, 0], r[k, 1], r[k, 3], r[k, 4], r[k, 5], s.K1, s.K2, s.K3)
                    for k in range(len(sim.t))])
    np.testing.assert_allclose(sim.u_free, law - sim.fault_estimate, rtol=1e-12, atol=1e-12)   # (15)
    offline = estimate_faults(sim.y, sim.u, s.T_win, s.Ts, estimator=toy)                  # the same seam
    np.testing.assert_array_equal(offline[1:], sim.fault_estimate[1:])


def test_a_linear_estimator_names_a_matrix_of_the_wrong_shape():
    good = _toy(1e-3)
    with pytest.raises(ValueError, match=r"C must be a finite array of shape \(4, 2\)"):
        LinearEstimator("bad", good.A, good.B, good.C[:3], good.D, noise_gain=1.0)
    assert not good.A.flags.writeable and good.start.shape == (2,)


@pytest.mark.parametrize("field, value, message", [
    ("A", np.zeros((2, 3)), r"A must be a finite array of shape \(2, 2\) \(n = len\(A\)\), got shape \(2, 3\)"),
    ("B", np.full((2, 5), np.nan), r"B must be a finite array of shape \(2, 5\) \(n = len\(A\)\), got shape \(2, 5\)"),
    ("D", np.zeros((4, 4)), r"D must be a finite array of shape \(4, 5\)"),
    ("start", [1.0, 2.0, 3.0], r"start must be a finite array of shape \(2,\) \(n = len\(A\)\), got shape \(3,\)")])
def test_a_linear_estimator_refuses_a_matrix_that_is_not_finite_or_of_its_shape(field, value, message):
    good = _toy(1e-3)
    kwargs = {**dict(A=good.A, B=good.B, C=good.C, D=good.D, start=None), field: value}
    with pytest.raises(ValueError, match=f"^{message}"):
        LinearEstimator("bad", noise_gain=1.0, **kwargs)


def test_a_linear_estimator_keeps_read_only_copies():
    A = np.array([[0.5]])
    est = LinearEstimator("copy", A, [[1.0, 0, 0, 0, 0]], np.ones((4, 1)), np.zeros((4, 5)), noise_gain=2.0)
    A[0, 0] = 9.0                                             # the caller's array changes nothing of it
    assert est.A[0, 0] == 0.5 and est.start.tolist() == [0.0] and est.noise_gain == 2.0
    assert not any(getattr(est, f).flags.writeable for f in ("A", "B", "C", "D", "start"))
