"""Set-up of a 1D run: the particle set on the device and the neighbour structure the step loops over.

:class:`ParticleSetup` checks the set (ascending finite positions, volumes,
zones, extent), adds the walls' ghosts (boundaries.py), puts positions, volumes
and zones on the device and builds the neighbour structure:

* ``update="once"`` (the fast path): the band of pair weights (structures/band.py),
  searched once in float64 whatever the run's precision — it happens once, and
  float32 positions far from the origin would otherwise misplace particles by a
  sizeable fraction of dx — with the accuracy options' weights (accuracy.py)
  folded into it or stored beside it;
* ``update="every_step"``: a search (structures/search1d.py) that finds the
  neighbours and weights in every call, in the run's precision.

Nothing here steps (stepper.py does).
"""

import time

import numpy as np
import warp as wp

from . import accuracy
from . import boundaries as bd
from .errors import ConfigError
from .kernels import get_kernel
from .neighbours import build_band, build_neighbour_list, make_hash_grid, make_search, points_from_x
from .sources import zone_table

PRECISIONS = {"float32": wp.float32, "float64": wp.float64}


def search_radius(kernel, config) -> float:
    """The kernel support shrunk by the geometry precision's margin, m.

    Pairs at exactly the cutoff contribute F'(support) = 0: drop them from the
    search, or round-off of the positions adds useless neighbours at
    r = support * h. F' vanishes at least quadratically there, so what the
    margin drops is below the precision's round-off.
    """
    precise = config.update == "once" or config.precision == "float64"
    return kernel.radius(config.h_ratio * config.dx) * (1.0 - (1e-9 if precise else 1e-4))


def check_geometry(particles, config, kernel, radius: float, boundary=None, owned=None) -> None:
    """ConfigError naming the first bad property of a 1D particle set (``owned``: a slab, whose
    extent and zones were checked on the whole set); ``boundary`` a boundaries.Prepared, if any."""
    p = particles
    if p.n < 2:
        raise ConfigError("dx", f"leaves {p.n} particle(s); need at least 2")
    if not np.all(np.isfinite(p.x)):
        raise ConfigError("x", "particle positions must be finite")
    if np.ndim(p.x) != 1 or not np.all(np.diff(p.x) > 0.0):
        raise ConfigError("x", "particle positions must be a 1D array in strictly ascending order")
    v, z = np.asarray(p.volume), np.asarray(p.zone_of)
    if v.shape != p.x.shape or not np.all(np.isfinite(v) & (v > 0.0)):
        raise ConfigError("volume", f"must be {p.n} finite volumes > 0 (one per particle)")
    if z.shape != p.x.shape or not np.all((z >= bd.GHOST) & (z < len(p.zones))):
        raise ConfigError("zone_of", f"must be {p.n} zone indices in [-1, {len(p.zones)}) (-2: a wall's ghost)")
    if owned is not None:
        return
    span = float(p.x[-1] - p.x[0])
    if span < radius:
        raise ConfigError("dx", f"{config.dx:g} m leaves {p.n} particles spanning {span:.4g} m "
                          f"(x = {p.x[0]:.4g} to {p.x[-1]:.4g} m), less than the kernel support "
                          f"{radius:.4g} m (= {kernel.support:g} h); refine dx or enlarge the domain")
    relaxed = np.full(p.n, -1)
    if boundary is not None:
        relaxed[boundary.relax] = boundary.target
    for i, zone in enumerate(p.zones):
        inside = p.x[(p.zone_of == i) | (relaxed == i)]
        if inside.size == 0:
            raise ConfigError("zones", f"source zone {i} [{zone.x_min}, {zone.x_max}] m holds no particle at "
                              f"dx = {config.dx} m; refine dx or widen the zone")
        width = float(inside.max() - inside.min()) + config.dx
        if width < radius:
            raise ConfigError("zones", f"source zone {i} is {width:.4g} m wide, less than the kernel support "
                              f"{radius:.4g} m (= {kernel.support:g} h); widen it or reduce h")


class ParticleSetup:
    """The particle set of a run on the device, and its neighbour structure (see the module docstring).

    Args: the Particles, a validated Medium and SolverConfig, the run's Warp device;
    ``boundaries`` a boundaries.Boundaries (prepared here) or, for a slab (``owned``
    = (lo, hi), distributed.py), its share of a boundaries.Prepared.

    Attributes:
        particles: the set with the walls' ghosts (zone_of = -2), if any.
        boundary: the boundaries.Prepared, or None.
        kernel, h (m), radius (m, the search's support), scalar, geometry_scalar.
        x64, x: positions on the device in float64 and in the run's precision;
        x_phase: float64 positions the kernels read for the driven phase (the
            geometry's own: float64 on the fast path, the run's precision widened
            exactly when searching).
        volume, zone_of, zones: per-particle volume (run precision), zone index,
            the zones' wave table (float64, sources.zone_table).
        structure: the neighbour structure the step loops over (a structures.band.Band
            or a structures.search1d.Search); band: the same Band, or None.
        options: the accuracy.FastPathOptions, or None (the paper's scheme).
        neighbour_counts: neighbours per particle (host), or None when searching.
        neighbour_time_s: seconds the search and the weights took.
    """

    def __init__(self, particles, medium, config, device, boundaries=None, owned=None):
        self.medium, self.config, self.device, self.owned = medium, config, device, owned
        self.kernel = get_kernel(config.kernel)
        self.scalar = PRECISIONS[config.precision]
        self.h = config.h_ratio * config.dx
        self.geometry_scalar = wp.float64 if config.update == "once" else self.scalar
        self.radius = search_radius(self.kernel, config)
        self.particles, self.boundary = particles, None
        if isinstance(boundaries, bd.Prepared):
            self.boundary = boundaries
            self.particles = particles = boundaries.particles
        elif boundaries is not None and not boundaries.empty:
            self.check_geometry()
            self.boundary = boundaries.prepare(particles, medium.c0, self.kernel.radius(self.h))
            self.particles = particles = self.boundary.particles
        self.check_geometry()
        self._upload(particles, medium)
        t0 = time.perf_counter()
        self._build_structure(particles, medium, config)
        wp.synchronize_device(device)
        self.neighbour_time_s = time.perf_counter() - t0

    def check_geometry(self) -> None:
        """ConfigError naming the first bad property of the set (see :func:`check_geometry`)."""
        check_geometry(self.particles, self.config, self.kernel, self.radius, self.boundary, self.owned)

    def _upload(self, p, medium):
        s, dev, g = self.scalar, self.device, self.geometry_scalar
        self.x64 = wp.array(p.x, dtype=wp.float64, device=dev)
        self.x = self.x64 if s == wp.float64 else wp.array(p.x, dtype=s, device=dev)
        self.x_phase = self.x64 if g == wp.float64 else wp.array(self.x.numpy().astype(np.float64), device=dev)
        self.volume = wp.array(p.volume, dtype=s, device=dev)
        self.zone_of = wp.array(p.zone_of, dtype=wp.int32, device=dev)
        self.zones = wp.array(zone_table(p.zones, medium.c0, medium.rho0).reshape(-1, 5) if p.zones
                              else np.zeros((1, 5)), dtype=wp.float64, device=dev)
        self.grad_scale = self.kernel.norm(1) / self.h**2

    def _build_structure(self, p, medium, config):
        s, dev, g = self.scalar, self.device, self.geometry_scalar
        x_geom = self.x64 if g == wp.float64 else self.x
        points = points_from_x(x_geom, g, dev)
        mass = wp.array(p.mass(medium.rho0), dtype=g, device=dev)
        grid = make_hash_grid(points, self.radius, g, dev) if config.search == "hashgrid" else None
        self._neighbours = None
        self.band, self.options, self.neighbour_counts = None, None, None
        if config.update == "once":
            self.band = build_band(x_geom, points, self.radius, self.kernel.kind, self.h, self.grad_scale, mass,
                                   config.search, g, s, dev, column_major=dev.is_cuda, grid=grid)
            self.neighbour_counts = self.band.counts
            if self.neighbour_counts[p.free].min(initial=1) == 0:
                raise ConfigError("h_ratio", "some free particles have no neighbour within the kernel support")
            # the options need the float64 neighbour list once, for their weights
            if not accuracy.is_plain(config):
                self.options = accuracy.FastPathOptions(config, self.band, p, medium, self.h, s, dev,
                                                        self.neighbours)
            self._neighbours = None  # nothing but the band is needed to step
            self.structure = self.band
        else:
            self.structure = make_search(config.search, self.x, points, self.radius, self.kernel.kind, self.h,
                                         self.grad_scale, mass, s, dev, grid)

    @property
    def neighbours(self):
        """The neighbour list (CSR, float64 ∂W/∂x) of the fast path, searched again on demand.

        The run itself keeps only the band of weights; this rebuilds the list with
        the configured search, for inspection and tests. None when searching.
        """
        if self.config.update != "once":
            return None
        if self._neighbours is None:
            dev = self.device
            points = points_from_x(self.x64, wp.float64, dev)
            self._neighbours = build_neighbour_list(self.x64, points, self.radius, self.kernel.kind, self.h,
                                                    self.grad_scale, self.config.search, wp.float64, dev)
        return self._neighbours

    @property
    def linear(self) -> int:
        """1 with the linearised rates (accuracy.py), else 0: what the kernels that store δρ take."""
        return int(self.options is not None and self.options.linear)

    def nbytes(self) -> int:
        """Device memory of the particle arrays, the structure and the options' tables, bytes."""
        arrays = {id(a): a for a in (self.x64, self.x, self.x_phase, self.volume, self.zone_of, self.zones)}
        total = sum(a.capacity for a in arrays.values()) + self.structure.nbytes()
        return total + (self.options.nbytes() if self.options is not None else 0)
