"""Obstacles in an open box: the fluid is a box less a solid body, whose surface is the only wall.

:class:`DiscObstacle` is the box [lo, hi] less the disc |x - c| < R (a rigid cylinder's cross-section):
it answers model/shapes.py's questions for the disc's surface alone,

    sd(x) = R - |x - c|,   c(x) = c + R (x - c) / |x - c|,   n(x) = -(x - c) / |x - c|

(negative in the fluid, the outward normal pointing into the body), and the box's faces are no wall:
a run closes them with absorbing layers (model/boundaries.py). :func:`fill_around` fills it:
model/filling.fill's lattice, its wall ghosts inside the body, and the fluid particles kept within
the box (filling.fill extends its lattice a support beyond a domain's bounds, where this domain's
sd is negative too).

Refused in one line (ConfigError): a disc not inside the box with a support to spare, and
(``check_thickness``) a disc not wider than the kernel support (its ghosts, which fill the body to a
support's depth, would reach across its centre, where no normal is defined).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.model import filling
from warp_acoustics.model.shapes import Disc, Domain


class DiscObstacle(Domain):
    """The box [lo, hi] (m) less the disc of ``radius`` (m) about ``centre`` (module doc)."""

    def __init__(self, centre, radius, lo, hi):
        self.disc = Disc(centre, radius)  # its surface is this domain's only wall
        self.centre, self.radius = self.disc.centre, self.disc.radius
        self.lo, self.hi = np.asarray(lo, dtype=np.float64).reshape(2), np.asarray(hi, dtype=np.float64).reshape(2)
        if not (np.all(self.centre - self.radius > self.lo) and np.all(self.centre + self.radius < self.hi)):
            raise ConfigError("radius", f"the disc of radius {self.radius:g} m about {self.centre.tolist()} must lie "
                              f"inside the box [{self.lo.tolist()}, {self.hi.tolist()}] m")
        self.tol = 1e-12 * self.radius

    def bounds(self):
        return self.lo.copy(), self.hi.copy()

    def signed_distance(self, x):
        return -self.disc.signed_distance(x)  # the disc's, its inside now outside the fluid

    def closest_point(self, x):
        return self.disc.closest_point(x)

    def normal(self, x):
        return -self.disc.normal(x)  # out of the fluid: into the body

    def check_thickness(self, radius: float, name: str = "dx") -> None:
        if self.radius <= radius:
            raise ConfigError(name, f"the obstacle's radius ({self.radius:.4g} m) must exceed the kernel support "
                              f"({radius:.4g} m): its ghosts would reach across its centre; enlarge it or refine dx")
        if np.any(self.centre - self.radius - radius < self.lo) or np.any(self.centre + self.radius + radius > self.hi):
            raise ConfigError(name, "the obstacle's ghosts and the fluid around it need a kernel support "
                              f"({radius:.4g} m) between the disc and the box")


def fill_around(obstacle: DiscObstacle, dx: float, radius: float) -> filling.Filling:
    """The filling of ``obstacle`` (module doc): lattice spacing ``dx`` (m, origin 0), ghosts within the kernel
    support ``radius`` (m) of the surface, the fluid particles within the box."""
    f = filling.fill(obstacle, dx, radius)
    lo, hi = obstacle.bounds()
    tol = 1e-9 * dx
    keep = np.all((f.x >= lo - tol) & (f.x <= hi + tol), axis=1)
    return dataclasses.replace(f, x=f.x[keep], volume=f.volume[keep])
