"""Fault-tolerance map and margins."""
import numpy as np
import pytest

from ftc_core import Scenario, classify, fault_tolerance_map, fault_tolerance_margins, scenario_min_transfer_time


def test_map_cells_match_the_offline_classification():
    s = Scenario()
    m = fault_tolerance_map(s, Fa1=[-0.5, 0.0, 0.3], Fa2=[-0.4, -0.2, 0.0, 0.2])
    assert m.classes.shape == (4, 3)
    for i, a2 in enumerate(m.Fa2):
        for j, a1 in enumerate(m.Fa1):
            s.fa1, s.fa2 = a1, a2
            c = classify(s, mode="offline")
            assert m.classes[i, j] == c.code
            assert m.T_min[i, j] == pytest.approx(c.T_min)


def test_positive_margin_of_actuator_1_is_S1_minus_eps1():
    # u1* >= 0 along the default transfer (F1, F2 increase) and u1* = 0 at rest,
    # so F_a1 <= min u1* + S1 - eps1 = 0.95
    g = fault_tolerance_margins(Scenario())
    assert g.accommodable[0, 1] == pytest.approx(0.95, abs=1e-9)


def test_margins_are_the_class_boundaries():
    s = Scenario()
    g = fault_tolerance_margins(s)
    for i in (0, 1):
        for side in (0, 1):
            for margin, limit in ((g.accommodable[i, side], s.Tf), (g.reachable[i, side], s.Tf_max)):
                Fa = np.zeros(2)
                Fa[i] = margin * (1 - 1e-3)
                assert scenario_min_transfer_time(s, s.F1_target, s.F2_target, Fa) <= limit
                Fa[i] = margin * (1 + 1e-2)
                assert scenario_min_transfer_time(s, s.F1_target, s.F2_target, Fa) > limit
    assert np.all(np.abs(g.reachable) >= np.abs(g.accommodable) - 1e-9)


def test_no_margin_when_the_healthy_transfer_is_not_accommodable():
    g = fault_tolerance_margins(Scenario(F1_target=1.0, F2_target=3.0, Tf=6.0))     # T_min = 6.37
    assert np.all(np.isnan(g.accommodable))
