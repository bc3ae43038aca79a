"""Bezier reference (9), the C2 quintic and switching with Reference.then."""
import numpy as np
import pytest

from ftc_core.reference import Reference, bezier_reference, quintic_coefficients, quintic_reference

T0, TF = 1.0, 4.0
START, TARGET = (1.0, 2.0), (1.5, 3.0)


@pytest.fixture
def bez() -> Reference:
    return bezier_reference(T0, TF, START, TARGET)


def test_bezier_midpoint_and_end_values(bez):
    # p(tau) = tau^2 (6 - 8 tau + 3 tau^2): p(1/2) = 1/4 * 2.75 = 0.6875, p'(1/2) = 6 - 6 + 1.5 = 1.5,
    # p''(1/2) = 12 - 24 + 9 = -3; F = F0 + dF p, F' = dF p'/Tf, F'' = dF p''/Tf^2
    r = bez(T0 + TF / 2)[0]
    dF = np.subtract(TARGET, START)
    assert r[[0, 3]] == pytest.approx(START + 0.6875 * dF, abs=1e-14)
    assert r[[1, 4]] == pytest.approx(1.5 * dF / TF, abs=1e-14)
    assert r[[2, 5]] == pytest.approx(-3.0 * dF / TF**2, abs=1e-14)


def test_bezier_second_derivative_jumps_to_12_at_start(bez):
    # p''(0) = 12: F'' = 12 (F(Tf) - F(0)) / Tf^2 right after t_start, 0 just before
    dF = np.subtract(TARGET, START)
    assert bez(T0)[0, [2, 5]] == pytest.approx(12 * dF / TF**2, abs=1e-14)
    assert bez(T0 - 1e-9)[0, [2, 5]] == pytest.approx([0.0, 0.0])


def test_bezier_rests_before_and_after(bez):
    # p(0) = p'(0) = 0 and p(1) = 1, p'(1) = p''(1) = 0 (p' = 12 tau - 24 tau^2 + 12 tau^3, p'' = 12 - 48 tau + 36 tau^2)
    before, after = bez([0.0, 0.5, T0]), bez([T0 + TF, T0 + TF + 0.5, 100.0])
    assert before[:, [0, 3]] == pytest.approx(np.tile(START, (3, 1)), abs=1e-14)
    assert before[:, [1, 4]] == pytest.approx(np.zeros((3, 2)), abs=1e-14)
    assert after[:, [0, 3]] == pytest.approx(np.tile(TARGET, (3, 1)), abs=1e-13)
    assert after[:, [1, 2, 4, 5]] == pytest.approx(np.zeros((3, 4)), abs=1e-13)
    assert bez.start == pytest.approx(START) and bez.target == pytest.approx(TARGET)
    assert bez.arrival == T0 + TF


def test_bezier_derivatives_match_finite_differences(bez):
    t = np.linspace(T0 + 0.1, T0 + TF - 0.1, 7)
    h = 1e-5
    r, rp, rm = bez(t), bez(t + h), bez(t - h)
    assert (rp[:, [0, 3]] - rm[:, [0, 3]]) / (2 * h) == pytest.approx(r[:, [1, 4]], abs=1e-8)
    assert (rp[:, [1, 4]] - rm[:, [1, 4]]) / (2 * h) == pytest.approx(r[:, [2, 5]], abs=1e-7)


def test_state_layout(bez):
    # state(t) = [[F1, F1', F1''], [F2, F2', F2'']]
    assert bez.state(T0 + TF / 2) == pytest.approx(bez(T0 + TF / 2)[0].reshape(2, 3))


def test_quintic_boundary_conditions():
    # F(0) = F0, F'(0) = v0, F''(0) = a0, F(T) = F_end, F'(T) = F''(T) = 0
    F0, v0, a0, F_end, T = 1.3, 0.2, -0.1, 2.0, 3.0
    c = quintic_coefficients(F0, v0, a0, F_end, T)
    p = np.polynomial.Polynomial(c)
    assert [p(0), p.deriv()(0), p.deriv(2)(0)] == pytest.approx([F0, v0, a0], abs=1e-14)
    assert [p(T), p.deriv()(T), p.deriv(2)(T)] == pytest.approx([F_end, 0.0, 0.0], abs=1e-12)


def test_quintic_from_rest_is_the_minimum_jerk_profile():
    # from rest to rest: F = F0 + h (10 tau^3 - 15 tau^4 + 6 tau^5); at tau = 1/2: 10/8 - 15/16 + 6/32 = 1/2
    c = quintic_coefficients(0.0, 0.0, 0.0, 2.0, 4.0)
    assert c == pytest.approx([0, 0, 0, 20 / 64, -30 / 256, 12 / 1024], abs=1e-15)


def test_then_is_c2_at_the_switch(bez):
    # replanning at t_r inside the transfer: quintic from the Bezier's state at t_r to a new target
    t_r = T0 + 0.37 * TF
    new = bez.then(t_r, quintic_reference(t_r, 5.0, bez.state(t_r), (1.8, 2.5)))
    left, right = new(t_r - 1e-9)[0], new(t_r)[0]
    assert right == pytest.approx(left, abs=1e-7)                        # F, F', F'' continuous
    assert new(t_r - 0.5)[0] == pytest.approx(bez(t_r - 0.5)[0], abs=1e-14)    # old part unchanged
    assert new.target == pytest.approx([1.8, 2.5]) and new.arrival == pytest.approx(t_r + 5.0)
    assert new(t_r + 5.0 + 1.0)[0] == pytest.approx([1.8, 0, 0, 2.5, 0, 0], abs=1e-12)


def test_then_after_arrival_rests_until_the_switch(bez):
    t_r = T0 + TF + 2.0
    new = bez.then(t_r, quintic_reference(t_r, 3.0, bez.state(t_r), (1.0, 1.0)))
    assert new(T0 + TF + 1.0)[0] == pytest.approx([*TARGET[:1], 0, 0, TARGET[1], 0, 0], abs=1e-12)
    assert new(t_r)[0, [0, 3]] == pytest.approx(TARGET, abs=1e-12)
    assert new.target == pytest.approx([1.0, 1.0])


def test_then_before_start_is_the_other(bez):
    other = bezier_reference(0.5, 2.0, START, (2.0, 2.0))
    assert bez.then(0.5, other) is other


def test_then_rejects_a_reference_starting_elsewhere(bez):
    with pytest.raises(ValueError, match="t_r"):
        bez.then(2.0, bezier_reference(2.5, 1.0, START, TARGET))
