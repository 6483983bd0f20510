"""Newmark-beta time integration constants.

For a step dt the Newmark relations

    u1 = u0 + dt v0 + dt^2 [(1/2 - beta) a0 + beta a1],     v1 = v0 + dt [(1 - gamma) a0 + gamma a1]

are solved for the new acceleration and velocity in terms of the new displacement:

    a1 = c0 (u1 - u0) - c2 v0 - c3 a0,       v1 = c1 (u1 - u0) - c4 v0 - c5 a0.

The default (beta = 1/4, gamma = 1/2: average acceleration) is unconditionally stable and
second-order accurate with no numerical damping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Newmark"]


@dataclass(frozen=True)
class Newmark:
    """Newmark constants for time step ``dt`` [s].

    Attributes
    ----------
    dt : float
        Time step [s].
    beta, gamma : float
        Newmark parameters (unconditionally stable for gamma >= 1/2, beta >= (gamma + 1/2)^2 / 4).
    """

    dt: float
    beta: float = 0.25
    gamma: float = 0.5

    def __post_init__(self):
        if not self.dt > 0:
            raise ValueError(f"time step must be positive, got {self.dt}")
        if not (self.beta > 0 and self.gamma >= 0.5):
            raise ValueError(f"Newmark needs beta > 0 and gamma >= 1/2, got {self.beta}, {self.gamma}")

    @property
    def c(self) -> tuple[float, float, float, float, float, float]:
        """(c0, c1, c2, c3, c4, c5) of the relations in the module docstring."""
        dt, b, g = self.dt, self.beta, self.gamma
        return (
            1.0 / (b * dt * dt),
            g / (b * dt),
            1.0 / (b * dt),
            1.0 / (2.0 * b) - 1.0,
            g / b - 1.0,
            dt * (g / (2.0 * b) - 1.0),
        )

    def history(self, u, v, a):
        """Terms of the effective load: (c0 u + c2 v + c3 a) for M, (c1 u + c4 v + c5 a) for C."""
        c0, c1, c2, c3, c4, c5 = self.c
        return c0 * u + c2 * v + c3 * a, c1 * u + c4 * v + c5 * a

    def update(self, u1, u0, v0, a0):
        """New velocity and acceleration from the new displacement."""
        c0, c1, c2, c3, c4, c5 = self.c
        du = np.asarray(u1) - u0
        return c1 * du - c4 * v0 - c5 * a0, c0 * du - c2 * v0 - c3 * a0
