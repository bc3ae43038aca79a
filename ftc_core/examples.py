"""Set-ups of the paper's figures, as :class:`ftc_core.Scenario` values over the defaults.

Used by :mod:`ftc_core.figures`, the dashboard's presets and the tests, so each
set-up is written once.
"""
from __future__ import annotations

FIG6_SCENARIO = dict(F1_target=3.5, F2_target=2.5, fa1=-0.7, ta1=1.0, fa2=0.0, T_end=20.0)
"""Figs. 6-7: a large increase of F1 (u1* of (7) peaks at about 0.51, near tau = 0.3: its F1' term
0.5 * 2.5 * 16/9 / 6 = 0.37 at tau = 1/3 and its F2' F2 / F1 term) and a fault F_a1 = -0.7 at
t = 1 s, which leaves u1* <= 1 - 0.7 - 0.05 = 0.25: dynamically severe."""
