"""Compile (or load from numba's cache) every kernel the dashboard calls, once per process."""
from __future__ import annotations

import logging
import time

from ftc_core import Scenario

log = logging.getLogger(__name__)
_warm = False
# (F_a1, T_a1): accommodable, dynamically severe, severe with a new target, severe without one
WARM_FAULTS = ((-0.5, 0.5), (-0.7, 0.5), (-0.9, 0.5), (-0.7, 3.0))


def warm_up() -> float:
    """Run short scenarios of every fault class through :func:`app.state.compute`.

    With and without replanning, that touches the closed loop, detection,
    every branch of the classification (kept plan, postponed arrival, new
    target, no continuation), the region map and the fault-tolerance map.
    Later calls return at once. Returns the seconds spent.
    """
    global _warm
    if _warm:
        return 0.0
    from app.compute import RunDiverged, compute

    t0 = time.perf_counter()
    for fa1, ta1 in WARM_FAULTS:
        for replan in (False, True):
            try:
                compute(Scenario(fa1=fa1, ta1=ta1, fa2=0.0, replan=replan))
            except RunDiverged:         # compiled all the same
                pass
    _warm = True
    spent = time.perf_counter() - t0
    log.info("numba kernels warm in %.1f s", spent)
    return spent
