"""ftc_core: flatness-based fault-tolerant control with algebraic derivative estimation.

A headless implementation of Mai, Join and Reger's rigid-body example: the plant
(2) with step actuator faults (6), the flat parametrization (3), the Bezier
reference (9), algebraic derivative estimation (1), fault estimation (10)-(11),
the tracking law (15) under saturation (4)-(5).
"""
from .derivative import DerivativeEstimator, derivative_weights, jacobi_estimator
from .fault_estimation import estimate_faults
from .scenario import Scenario
from .simulation import Simulation, simulate

__all__ = ["DerivativeEstimator", "Scenario", "Simulation", "derivative_weights", "estimate_faults",
           "jacobi_estimator", "simulate"]
