"""Saturation (4), (5) and the admissible interval of Section 5."""
import numpy as np
import pytest

from ftc_core.saturation import admissible_interval, sat


@pytest.mark.parametrize("x, expected", [(2.0, 1.0), (1.0, 1.0), (0.3, 0.3), (-0.999, -0.999), (-1.0, -1.0),
                                         (-5.0, -1.0)])
def test_sat_hand_values(x, expected):
    # (4) with S = 1: S for x >= S, x inside, -S for x <= -S
    assert sat(x, 1.0) == expected


def test_admissible_interval_without_fault():
    # [-S + eps, S - eps] = [-0.95, 0.95] and [-0.55, 0.55] for S = (1, 0.6), eps = 0.05
    lo, hi = admissible_interval(np.array([1.0, 0.6]), np.array([0.05, 0.05]))
    assert lo == pytest.approx([-0.95, -0.55]) and hi == pytest.approx([0.95, 0.55])


def test_admissible_interval_shifted_by_the_fault():
    # [-S + Fa + eps, S + Fa - eps]: u1 in [-1 + 0.3 + 0.05, 1 + 0.3 - 0.05] = [-0.65, 1.25],
    # u2 in [-0.6 - 0.2 + 0.05, 0.6 - 0.2 - 0.05] = [-0.75, 0.35]
    lo, hi = admissible_interval(np.array([1.0, 0.6]), np.array([0.05, 0.05]), np.array([0.3, -0.2]))
    assert lo == pytest.approx([-0.65, -0.75]) and hi == pytest.approx([1.25, 0.35])


def test_admissible_interval_broadcasts():
    # one S and eps for a grid of fault amplitudes: the width 2 (S - eps) = 1.9 never changes
    Fa = np.linspace(-0.5, 0.5, 5)
    lo, hi = admissible_interval(1.0, 0.05, Fa)
    assert lo.shape == (5,) and hi - lo == pytest.approx(np.full(5, 1.9))
