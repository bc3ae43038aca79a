"""Plant (2): right-hand side, RK4 step across fault times, invariants."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftc_core.faults import ActuatorFault, FaultModel
from ftc_core.model import PAPER_BODY
from ftc_core.plant import rhs, rk4_step

P = PAPER_BODY.coef
NONE = FaultModel().packed


def steps(*terms) -> np.ndarray:
    """Packed step faults ``(actuator, amplitude, time)``."""
    return FaultModel(tuple(ActuatorFault(i, "step", a, t) for i, a, t in terms)).packed


def test_rhs_hand_value():
    # x=(1,2,3), u=(0.5,-0.5), f=(0.1,0.2):
    # x1' = (-0.15*2*3 + 0.5 + 0.1)/0.5 = -0.6; x2' = (0.05*1*3 - 0.5 + 0.2)/0.4 = -0.375; x3' = 0.1*1*2/0.55 = 4/11
    assert rhs(P, 1.0, 2.0, 3.0, 0.5, -0.5, 0.1, 0.2) == pytest.approx((-0.6, -0.375, 4.0 / 11.0), abs=1e-14)


def test_faults_enter_like_inputs():
    # (2): f_a,i is added to u_i, so (u, f) = (0.2, 0.1) and (0.3, 0.0) give the same x'
    assert rhs(P, 1.2, -0.4, 2.1, 0.2, -0.1, 0.1, 0.05) == pytest.approx(rhs(P, 1.2, -0.4, 2.1, 0.3, -0.05, 0.0, 0.0))


def _energy_momentum(x):
    # unforced (2): sum M_i b_i x_i x_i' = x1 x2 x3 (-0.15 b1 + 0.05 b2 + 0.1 b3) = 0 for b = (1,1,1) (kinetic
    # energy 0.5 x1^2 + 0.4 x2^2 + 0.55 x3^2, times 2) and b = M = (0.5, 0.4, 0.55) (|angular momentum|^2)
    M = np.array([0.5, 0.4, 0.55])
    return np.sum(M * x**2), np.sum(M**2 * x**2)


def test_rk4_conserves_energy_and_momentum_without_inputs():
    x = np.array([1.0, 0.5, -2.0])
    e0 = _energy_momentum(x)
    for k in range(2000):
        x = np.array(rk4_step(P, NONE, *x, k * 1e-3, 1e-3, 0.0, 0.0))
    assert _energy_momentum(x) == pytest.approx(e0, rel=1e-10)


def test_rk4_matches_reference_solution_and_is_fourth_order():
    # constant inputs and a fault active from t = 0: compare one step with a tight-tolerance integration
    x0, u, f = np.array([1.0, 0.2, 2.0]), (0.3, -0.1), (0.05, -0.02)
    F = steps((1, f[0], 0.0), (2, f[1], 0.0))

    def exact(h):
        sol = solve_ivp(lambda t, x: rhs(P, *x, *u, *f), (0, h), x0, rtol=1e-13, atol=1e-14, method="DOP853")
        return sol.y[:, -1]

    errs = [np.max(np.abs(np.array(rk4_step(P, F, *x0, 0.0, h, *u)) - exact(h))) for h in (0.2, 0.1)]
    assert errs[1] < 1e-7
    assert errs[0] / errs[1] == pytest.approx(32, rel=0.25)     # local error O(h^5)


def test_fault_switches_exactly_at_its_time_inside_a_step():
    # fault at t = 0.3 h, u = 0, from x = (1, 0, 0): x2 = x3 = 0 stay, x1' = 2 f after T_a, so
    # x1(h) = 1 + 2 f (h - 0.3 h) = 1 + 1.4 f h exactly (RK4 is exact on a constant slope)
    h, fa = 0.01, 0.3
    x1, _, _ = rk4_step(P, steps((1, fa, 0.3 * h)), 1.0, 0.0, 0.0, 0.0, h, 0.0, 0.0)
    assert x1 == pytest.approx(1.0 + 1.4 * fa * h, abs=1e-15)


def test_no_leak_into_the_step_before_the_fault():
    # (6) is zero before T_a: the step [T_a - h, T_a) must not see the fault (no impulse h F_a / 6)
    h, fa = 0.01, 0.3
    x1, _, _ = rk4_step(P, steps((1, fa, h)), 1.0, 0.0, 0.0, 0.0, h, 0.0, 0.0)
    assert x1 == 1.0
    x1, _, _ = rk4_step(P, steps((1, fa, 0.0)), 1.0, 0.0, 0.0, 0.0, h, 0.0, 0.0)    # on from the step's start
    assert x1 == pytest.approx(1.0 + 2.0 * fa * h, abs=1e-15)


def test_two_faults_inside_one_step_split_it_twice():
    # u = 0 from x = (1, 0, 0): f1 = 0.3 from 0.2 h, f2 = -0.2 from 0.6 h; x1' = 2 f1 after 0.2 h -> 1.6 f1 h;
    # x2' = f2 / 0.4 = 2.5 f2 after 0.6 h -> 0.4 h * 2.5 f2; x3' = 0.1 x1 x2 / 0.55 ~ (0.1/0.55) 2.5 f2 (t - 0.6 h)
    # -> (0.1/0.55) 2.5 f2 (0.4 h)^2 / 2 (x1 ~ 1); the couplings through x2 x3 are O(h^3)
    h = 0.01
    x1, x2, x3 = rk4_step(P, steps((1, 0.3, 0.2 * h), (2, -0.2, 0.6 * h)), 1.0, 0.0, 0.0, 0.0, h, 0.0, 0.0)
    assert x1 == pytest.approx(1.0 + 1.6 * 0.3 * h, abs=1e-12)
    assert x2 == pytest.approx(0.4 * h * 2.5 * -0.2, abs=1e-9)
    assert x3 == pytest.approx(0.1 / 0.55 * 2.5 * -0.2 * (0.4 * h) ** 2 / 2, rel=1e-2)


def test_loss_of_effectiveness_is_a_weaker_actuator():
    # a 25 % loss on both actuators is the same plant driven by 0.75 u
    x0, u = (1.0, 0.3, 2.0), (0.4, -0.2)
    F = FaultModel((ActuatorFault(1, "loss", 0.25, 4.0), ActuatorFault(2, "loss", 0.25, 4.0))).packed
    lossy = rk4_step(P, F, *x0, 5.0, 1e-3, *u)
    weak = rk4_step(P, NONE, *x0, 5.0, 1e-3, 0.75 * u[0], 0.75 * u[1])
    assert lossy == pytest.approx(weak, abs=1e-15)
