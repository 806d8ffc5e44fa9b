"""The solver's set-up of a particle set: its media, its checks, the structure it gets.

Functions of the host-side data that :class:`warp_acoustics.solver.simulation.Simulation` (and the
ranks' set-up, parallel/ranks.py) read before anything is built on the device: the
medium of each particle (several media: regions), the geometry's checks against the
kernel support, the point sources' checks, and the rule that names the neighbour
structure a run builds (:func:`structure_kind`); then what is built from them: the
structure over the particles and the walls' ghosts (:func:`build_structure`), the
gradient correction folded into its weights (:func:`correct_weights`), the point
sources' distributions (:func:`source_weights`). Each refuses bad input with one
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
from warp_acoustics.physics.accuracy import kgc_lattice, kgc_rows
from warp_acoustics.structures import build_csr, build_lattice
from warp_acoustics.structures.band import build_band
from warp_acoustics.structures.search import build_search

#: smoothing length of a point source's distribution over dx (the cubic spline's support is twice it)
SOURCE_H_RATIO = 3.0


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


def all_points(particles: ParticleSet, boundary=None) -> tuple:
    """(positions (N + G, d) m, volumes (N + G,) m^d): the real particles, then the walls' ghosts of
    ``boundary`` (a boundary_kernels.PreparedBoundaries, or None)."""
    p, b = particles, boundary
    if b is None or not b.ghost_x.shape[0]:
        return p.x, p.volume
    return np.concatenate([p.x, b.ghost_x]), np.concatenate([p.volume, b.ghost_volume])


def build_structure(kind: str, config: SolverConfig, particles: ParticleSet, boundary, rho_w: float, kernel,
                    h: float, scalar, device):
    """The neighbour structure ``kind`` (:func:`structure_kind`) over the particles and the walls' ghosts, its
    weights rho_w V_j ∇_i W_ij (``rho_w``: ρ0 with one medium, 1 with several: geometric weights), h in m."""
    c, p = config, particles
    if kind == "lattice":
        return build_lattice(p.shape, p.box.periodic, p.dim, p.dx, float(p.volume[0]), rho_w, kernel, h, scalar,
                             device)
    x_all, v_all = all_points(p, boundary)
    if kind == "search":  # found in every rate call (structures/search.py), walls' ghosts included
        return build_search(x_all, rho_w * v_all, p.box.period(), p.box.lo, p.box.hi, kernel, h, scalar, device,
                            search=c.search)
    if kind == "band":  # d = 1: the 1D fast path's band (structures/band.py), walls' ghosts included
        return build_band(x_all[:, 0], rho_w * v_all, float(p.box.period()[0]), kernel, h, scalar, device,
                          search=c.search, n_real=p.n)
    return build_csr(x_all, rho_w * v_all, p.box.period(), p.box.lo, p.box.hi, kernel, h, scalar, device,
                     search=c.search)


def correct_weights(structure, particles: ParticleSet, boundary, kernel, h_ratio: float, rho_w: float) -> np.ndarray:
    """Fold the kernel gradient correction L_i = M_i^-1 into ``structure``'s weights; returns the L_i (N, d, d)."""
    p, d = particles, particles.dim
    if structure.kind == "lattice":  # one moment for the whole periodic lattice
        lmat = kgc_lattice(structure, kernel, h_ratio, d)
        return np.broadcast_to(lmat, (p.n, d, d))
    offsets, nbr, w = structure.host_lists()
    x_all, _ = all_points(p, boundary)
    w, lmat = kgc_rows(x_all, p.box, offsets, nbr, w, rho_w, p.n)
    structure.set_weights(w)
    return lmat


def source_weights(source: PointSource, particles: ParticleSet, kernel, h_ratio=None) -> tuple:
    """(particle indices int32, ŵ_i float64 1/m^d) of a point source: W(|x_i - x_s|, h_s) / Σ_k V_k W_ks, so that
    Σ_i V_i ŵ_i = 1, h_s = ``h_ratio`` dx (None: SOURCE_H_RATIO); ConfigError where no particle is in reach."""
    p = particles
    hs = validation.positive("source_h_ratio", h_ratio if h_ratio is not None else SOURCE_H_RATIO) * p.dx
    r = np.linalg.norm(p.box.minimum_image(p.x - np.asarray(source.position, dtype=np.float64)), axis=1)
    idx = np.nonzero(r < kernel.radius(hs))[0]
    w = kernel.w(r[idx], hs, dim=p.dim)
    total = float(np.sum(p.volume[idx] * w))
    if idx.size == 0 or total <= 0.0:
        raise ConfigError("source position", f"no particle lies within the source support around "
                          f"{tuple(source.position)}")
    return idx.astype(np.int32), w / total
