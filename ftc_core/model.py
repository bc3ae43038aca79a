"""The plant model: the rigid body (2) and every coefficient derived from it.

``M_i x_i' = C_i x_j x_k + u_i + f_a,i`` with inertia-like coefficients
``M = (M1, M2, M3)`` and couplings ``C = (C1, C2, C3)``; the paper's body is
``M = (0.5, 0.4, 0.55)``, ``C = (-0.15, 0.05, 0.1)``. The flat outputs are
``F1 = x1`` and ``F2 = x3``; the numbers of (3), (7), (8), (10) and (11) all
follow from ``M`` and ``C``:

* (3): ``x2 = (M3 / C3) F2' / F1``, the paper's 5.5;
* (7): ``u1* = M1 F1' - C1 (M3 / C3) F2' F2 / F1``, the paper's 0.5 and 0.825;
* (8): ``u2* = M2 (M3 / C3) (F2'' F1 - F2' F1') / F1^2 - C2 F1 F2``, the paper's 2.2 and 0.05.

Compiled code receives the coefficients packed in one array,
:attr:`RigidBody.coef`, indexed by the constants below; nothing else in the
package writes one of these numbers.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# indices into RigidBody.coef
M1, M2, M3, C1, C2, C3, IM1, IM2, IM3, K_X2, K_U1, K_U2 = range(12)


@dataclass(frozen=True)
class RigidBody:
    """An underactuated rigid body (2) with two actuated axes.

    Parameters
    ----------
    M : (M1, M2, M3)
        Inertia-like coefficients multiplying ``x_i'``; all nonzero.
    C : (C1, C2, C3)
        Gyroscopic couplings; ``C3 != 0`` (else ``F1, F2`` are not flat outputs).

    Attributes
    ----------
    coef : (12,) read-only array
        ``M1, M2, M3, C1, C2, C3, 1/M1, 1/M2, 1/M3``, then ``K_X2 = M3/C3`` of (3),
        ``K_U1 = -C1 M3/C3`` of (7) and ``K_U2 = M2 M3/C3`` of (8).
    """

    M: tuple = (0.5, 0.4, 0.55)
    C: tuple = (-0.15, 0.05, 0.1)
    coef: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        M, C = (tuple(float(v) for v in a) for a in (self.M, self.C))
        if len(M) != 3 or len(C) != 3:
            raise ValueError(f"M and C must have 3 entries each, got M={self.M}, C={self.C}")
        if not all(np.isfinite(M + C)) or 0.0 in M:
            raise ValueError(f"M must be finite and nonzero, C finite, got M={M}, C={C}")
        if C[2] == 0.0:
            raise ValueError("C3 must be nonzero: with C3 = 0, x2 does not follow from F1, F2 (3)")
        k_x2 = M[2] / C[2]
        coef = np.array([*M, *C, 1 / M[0], 1 / M[1], 1 / M[2], k_x2, -C[0] * k_x2, M[1] * k_x2])
        coef.setflags(write=False)
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "coef", coef)


PAPER_BODY = RigidBody()
"""The body of the paper, (2)."""
