"""Plant (2) with step actuator faults (6): right-hand side, RK4 step, invariants."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftc_core.plant import actuator_fault, rhs, rk4_step, step_fault


def test_rhs_hand_value():
    # x=(1,2,3), u=(0.5,-0.5), f=(0.1,0.2):
    # x1' = (-0.15*2*3 + 0.5 + 0.1)/0.5 = -0.6; x2' = (0.05*1*3 - 0.5 + 0.2)/0.4 = -0.375; x3' = 0.1*1*2/0.55 = 4/11
    assert rhs(1.0, 2.0, 3.0, 0.5, -0.5, 0.1, 0.2) == pytest.approx((-0.6, -0.375, 4.0 / 11.0), abs=1e-14)


def test_faults_enter_like_inputs():
    # (2): f_a,i is added to u_i, so (u, f) = (0.2, 0.1) and (0.3, 0.0) give the same x'
    assert rhs(1.2, -0.4, 2.1, 0.2, -0.1, 0.1, 0.05) == pytest.approx(rhs(1.2, -0.4, 2.1, 0.3, -0.05, 0.0, 0.0))


def test_step_fault():
    # (6): f = F_a sigma(t - T_a), sigma(0) = 1
    assert step_fault(3.999, 0.3, 4.0) == 0.0
    assert step_fault(4.0, 0.3, 4.0) == 0.3
    assert step_fault(7.0, -0.2, 4.0) == -0.2


def _energy_momentum(x):
    # unforced (2): sum M_i b_i x_i x_i' = x1 x2 x3 (-0.15 b1 + 0.05 b2 + 0.1 b3) = 0 for b = (1,1,1) (kinetic
    # energy 0.5 x1^2 + 0.4 x2^2 + 0.55 x3^2, times 2) and b = M = (0.5, 0.4, 0.55) (|angular momentum|^2)
    M = np.array([0.5, 0.4, 0.55])
    return np.sum(M * x**2), np.sum(M**2 * x**2)


def test_rk4_conserves_energy_and_momentum_without_inputs():
    x = np.array([1.0, 0.5, -2.0])
    e0 = _energy_momentum(x)
    for k in range(2000):
        x = np.array(rk4_step(*x, k * 1e-3, 1e-3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    assert _energy_momentum(x) == pytest.approx(e0, rel=1e-10)


def test_rk4_matches_reference_solution_and_is_fourth_order():
    # constant inputs and an active fault: compare one step with a tight-tolerance integration
    x0, u, f = np.array([1.0, 0.2, 2.0]), (0.3, -0.1), (0.05, -0.02)

    def exact(h):
        sol = solve_ivp(lambda t, x: rhs(*x, *u, *f), (0, h), x0, rtol=1e-13, atol=1e-14, method="DOP853")
        return sol.y[:, -1]

    errs = [np.max(np.abs(np.array(rk4_step(*x0, 0.0, h, *u, f[0], 0.0, f[1], 0.0)) - exact(h)))
            for h in (0.2, 0.1)]
    assert errs[1] < 1e-7
    assert errs[0] / errs[1] == pytest.approx(32, rel=0.25)     # local error O(h^5)


def test_rk4_sees_fault_starting_inside_the_step():
    # fault at t = 0.5 h: stages at t (a), t + h/2 (b, c), t + h (d); x1' = 2 (u1 + f1) from x = (1, 0, 0):
    # x1(h) = 1 + h/6 * (0 + 2*2f + 2*2f + 2f) = 1 + (5/3) f h for u = 0
    h, fa = 0.01, 0.3
    x1, _, _ = rk4_step(1.0, 0.0, 0.0, 0.0, h, 0.0, 0.0, fa, 0.5 * h, 0.0, 0.0)
    assert x1 == pytest.approx(1.0 + 5.0 / 3.0 * fa * h, abs=1e-15)


def test_multiplicative_fault_as_additive():
    # (1 - 0.25) u = u + f with f = -0.25 u, from T_a on; the step (6) adds on top
    assert actuator_fault(3.0, 2.0, 0.1, 4.0, 0.25) == 0.0
    assert actuator_fault(5.0, 2.0, 0.1, 4.0, 0.25) == pytest.approx(0.1 - 0.5)
    # a 25 % loss on both actuators is the same plant driven by 0.75 u
    x0, u = (1.0, 0.3, 2.0), (0.4, -0.2)
    lossy = rk4_step(*x0, 5.0, 1e-3, *u, 0.0, 0.0, 0.0, 0.0, 0.25, 0.25)
    weak = rk4_step(*x0, 5.0, 1e-3, 0.75 * u[0], 0.75 * u[1], 0.0, 0.0, 0.0, 0.0)
    assert lossy == pytest.approx(weak, abs=1e-15)
