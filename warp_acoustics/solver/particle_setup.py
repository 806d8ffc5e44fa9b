"""The solver's set-up of a particle set: its media, its checks, the structure it gets.

Functions of the host-side data that :class:`warp_acoustics.solver.simulation.Simulation` (and the
ranks' set-up, parallel/ranks.py) read before anything is built on the device: the
medium of each particle (several media: regions), the geometry's checks against the
kernel support, the point sources' checks, and the rule that names the neighbour
structure a run builds (:func:`structure_kind`). Each refuses bad input with one
ConfigError naming the parameter.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from warp_acoustics.solver import step_kernels as eqn
from warp_acoustics import validation
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.geometry import ParticleSet
from warp_acoustics.model.point_sources import PointSource


def assign_media(particles: ParticleSet, medium: Medium, regions: Sequence, interface_form: str) -> tuple:
    """(ρ0 (N,) kg/m^3, c0 (N,) m/s, form): each particle's medium — ``medium``, or the last of the
    ``regions`` ((Medium, inside(x (N, d)) -> mask) pairs) containing it — and the interface form's index
    in step_kernels.INTERFACE_FORMS (-1: one medium, no regions)."""
    n = particles.n
    rho0 = np.full(n, medium.rho0)
    c0 = np.full(n, medium.c0)
    try:
        regions = list(regions)
    except TypeError:
        raise ConfigError("regions", "must be a sequence of (Medium, inside) pairs") from None
    for k, region in enumerate(regions):
        try:
            med, inside = region
        except (TypeError, ValueError):
            raise ConfigError("regions", f"region {k} must be a pair (Medium, inside)") from None
        validation.instance("regions", med, Medium)
        med.validate()
        mask = np.asarray(inside(particles.x), dtype=bool).reshape(-1)
        if mask.shape != (n,):
            raise ConfigError("regions", f"region {k}'s inside() must return {n} booleans, got {mask.shape}")
        rho0[mask], c0[mask] = med.rho0, med.c0
    form = -1
    if regions:
        form = eqn.INTERFACE_FORMS.index(validation.choice("interface_form", interface_form, eqn.INTERFACE_FORMS))
    return rho0, c0, form


def check_geometry(particles: ParticleSet, radius: float) -> None:
    """ConfigError unless every axis is longer than the kernel support ``radius`` (m), every periodic one
    longer than two, and every particle inside the box (within half a spacing)."""
    p, box = particles, particles.box
    span = box.lengths
    if np.any(span < radius):
        a = int(np.argmin(span))
        raise ConfigError("box", f"axis {a} is {span[a]:.4g} m long, shorter than the kernel support "
                          f"{radius:.4g} m; enlarge the box or refine dx")
    period = box.period()
    if np.any((period > 0.0) & (period <= 2.0 * radius)):
        raise ConfigError("box", f"a periodic axis must be longer than two kernel supports ({2 * radius:.4g} m)")
    lo, hi = np.asarray(box.lo), np.asarray(box.hi)
    tol = 0.5 * p.dx
    if np.any(p.x < lo - tol) or np.any(p.x > hi + tol):
        raise ConfigError("x", "particles must lie inside the box")


def check_sources(sources: Sequence, box, dim: int) -> None:
    """ConfigError unless each of ``sources`` is a PointSource with ``dim`` coordinates inside ``box``."""
    for k, s in enumerate(sources):
        validation.instance("sources", s, PointSource)
        pos = np.asarray(s.position, dtype=np.float64)
        if pos.shape != (dim,):
            raise ConfigError("source position", f"source {k} needs {dim} coordinates, got {pos.shape[0]}")
        if np.any(pos < np.asarray(box.lo)) or np.any(pos > np.asarray(box.hi)):
            raise ConfigError("source position", f"source {k + 1} at ({', '.join(f'{float(c):g}' for c in pos)}) "
                              f"m lies outside the domain [{box.lo}, {box.hi}] m")


def structure_kind(request: str, config: SolverConfig, particles: ParticleSet) -> str:
    """The structure a run builds (``search``, ``band``, ``lattice`` or ``csr``) for the structure asked of the
    set-up (``request``: the config's, ``auto`` made ``band`` on a sorted 1D set and ``csr`` where walls have
    ghosts, by :class:`Simulation`): ``update="every_step"`` the search; else the band or the lattice where asked,
    ``auto`` the lattice on an exact lattice (the gradient correction: fully periodic) when ``search`` is hashgrid;
    else the CSR. ConfigError where a lattice is asked for and none applies. The one rule the solver and the
    ranks' set-up (parallel/ranks.py) read."""
    p = particles
    exact_lattice = p.shape is not None and bool(np.all(p.volume == p.volume[0]))
    lattice_ok = exact_lattice and (config.correction == "none" or all(p.box.periodic))
    if request == "lattice" and not lattice_ok:
        raise ConfigError("structure", "lattice needs an exact lattice (no jitter), and a fully periodic box "
                          "with the gradient correction; use csr")
    if config.update == "every_step":
        return "search"
    if request in ("band", "lattice"):
        return request
    return "lattice" if request == "auto" and lattice_ok and config.search == "hashgrid" else "csr"
