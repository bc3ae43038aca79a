"""ftc_core: flatness-based fault-tolerant control with algebraic derivative estimation.

A headless implementation of the rigid-body example of Mai, Join and Reger:
the plant (2) with step actuator faults (6), the flat parametrization (3), the
Bezier reference (9), algebraic derivative estimation (1), fault estimation
(10)-(11), the tracking law (15) under saturation (4)-(5), reachable regions,
the three fault classes and online replanning (Sections 5-6).
"""
from .classification import (ACCOMMODABLE, DYNAMICALLY_SEVERE, FAULT_CLASSES, SEVERE, Classification,
                             classify)
from .derivative import DerivativeEstimator, derivative_weights, jacobi_estimator
from .detection import Detection, detect_faults
from .fault_estimation import estimate_faults
from .outcome import FAILED, SATURATED, TRACKED, VERDICTS, Outcome, outcome
from .reference import Reference, bezier_reference, quintic_reference
from .regions import min_transfer_time, nominal_limits, scenario_min_transfer_time
from .scenario import Scenario
from .simulation import Simulation, simulate
from .tolerance import FaultToleranceMap, FaultToleranceMargins, fault_tolerance_map, fault_tolerance_margins

__all__ = [
    "ACCOMMODABLE", "DYNAMICALLY_SEVERE", "SEVERE", "FAULT_CLASSES", "Classification", "classify",
    "DerivativeEstimator", "derivative_weights", "jacobi_estimator",
    "Detection", "detect_faults", "estimate_faults",
    "TRACKED", "SATURATED", "FAILED", "VERDICTS", "Outcome", "outcome",
    "Reference", "bezier_reference", "quintic_reference",
    "min_transfer_time", "nominal_limits", "scenario_min_transfer_time",
    "Scenario", "Simulation", "simulate",
    "FaultToleranceMap", "FaultToleranceMargins", "fault_tolerance_map", "fault_tolerance_margins",
]
