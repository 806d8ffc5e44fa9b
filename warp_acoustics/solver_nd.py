"""The d-dimensional solver (d = 1, 2, 3): eqs. (4)-(6) on fixed particles, leapfrog, on Warp.

PDE (linear acoustics, about rest): ∂δρ/∂t = -ρ0 ∇·u (+ ρ0 Σ_s Q_s(t) δ(x - x_s)),
ρ0 ∂u/∂t = -∇p, p = c0^2 δρ — discretised by the SPH sums of equations_nd.py
over a neighbour structure built once (structures/), and by the kick-drift-kick
leapfrog of solver.py (δρ at whole steps, u at half steps; second order in
time, one evaluation of each rate per step).

Stability: on the lattice, CFL = c0 dt / h <= 2 / (h max_k |g(k)|) over every
wavevector k (:func:`warp_acoustics.stability.max_stable_cfl_nd`); a larger
CFL is refused unless ``allow_unstable``.

The parts, each small:

* :class:`SimulationND` set-up — particles and neighbours (the structure, the
  gradient correction folded into its weights once), sources' weights;
* the step (two launches plus one per point source) and its graph;
* the guard — acoustic energy and finiteness every ``check_interval`` steps;
  the energy may not exceed ``energy_growth_limit`` times the initial energy
  plus the work the sources did on the field;
* state in and out — :meth:`SimulationND.snapshot`, the last good state kept
  on the device for :class:`SimulationDiverged`;
* several media (``regions``) — ρ0 and c0 per particle, masses m_j = ρ0_j V_j,
  p_i = c0_i^2 δρ_i, the time step and the CFL number from the fastest medium,
  and an interface form (equations_nd.INTERFACE_FORMS) that couples them. The
  structure then stores geometric weights V_j ∇_i W_ij (the lattice structure
  keeps its one weight per offset: the volumes are equal, only the masses
  differ) and the kernels read per-particle ρ0, c0 and Z = ρ0 c0 arrays (point sources
  inject with their particles' own ρ0 and c0); with one medium none of this is compiled in
  (the kernels and weights are the ones above).

The 1D scenes run on solver.Simulation, whose banded neighbour table is the 1D
fast path; this solver runs d = 1 too (through the lattice or CSR structures),
which the tests use to cross-check the two.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
import warp as wp

from . import equations_nd as eqn
from . import validation
from .errors import ConfigError, SimulationDiverged
from .kernels import get_kernel
from .geometry import ParticleSet
from .solver import PRECISIONS, Medium, SolverConfig, resolve_device
from .stability import gradient_moment_nd, max_stable_cfl_nd
from .structures import STRUCTURES, build_csr, build_lattice

ND_SEARCHES = ("hashgrid", "allpairs")
#: smoothing length of a point source's distribution over dx (the cubic spline's support is twice it)
SOURCE_H_RATIO = 3.0


@dataclass
class SnapshotND:
    """The state at one time level, on the host in float64.

    Attributes:
        step: step index n.   t: time t^n, s.
        x: positions, m, (N, d) (the particle set's own array: do not modify).
        drho: δρ, kg/m^3, (N,).   p: pressure, Pa, (N,).   u: velocity at t^n, m/s, (N, d).
    """

    step: int
    t: float
    x: np.ndarray
    drho: np.ndarray
    p: np.ndarray
    u: np.ndarray


def check_config_nd(config: SolverConfig, dim: int) -> float:
    """Validate ``config`` for a d-dimensional run; returns the lattice CFL limit. ConfigError otherwise."""
    validation.instance("config", config, SolverConfig)
    dataclasses.replace(config, allow_unstable=True).validate()  # every 1D check but its CFL limit
    if config.update != "once":
        raise ConfigError("update", f"2D/3D runs search once (particles are fixed): need update='once', got "
                          f"{config.update!r}")
    if config.diffusion != 0.0:
        raise ConfigError("diffusion", "density diffusion is implemented on the 1D fast path only; use 0 in 2D/3D")
    kernel = get_kernel(config.kernel)
    limit = max_stable_cfl_nd(kernel, config.h_ratio, dim, config.correction)
    if config.cfl > limit and not config.allow_unstable:
        raise ConfigError("cfl", f"{config.cfl} exceeds the leapfrog stability limit {limit:.4g} of the "
                          f"{kernel.name} kernel at h_ratio {config.h_ratio} in {dim}D (correction "
                          f"{config.correction}); allowed: 0 < cfl <= {limit:.4g}")
    return limit


class SimulationND:
    """SPH linear acoustics on a fixed particle set in 1, 2 or 3 dimensions.

    Args:
        particles: a geometry.ParticleSet (positions (N, d) float64, volumes, box).
        medium: sound speed and rest density.
        config: the method (dx, h_ratio, kernel, cfl, precision, device, correction,
            formulation, graph, guard; ``neighbours`` picks the CSR search).
        sources: point_sources.PointSource list (volume velocity Q(t) each).
        structure: ``auto`` (the lattice structure on an exact lattice where it
            applies, else CSR), ``lattice`` or ``csr``.
        source_h_ratio: smoothing length of the source distribution over dx
            (default SOURCE_H_RATIO). A source spread over the method's own h
            (1.3 dx) pumps grid-scale noise into its core that the wave carries
            away; spread over 3 dx it excites the resolved waves only, and much
            wider it smears the source itself (docs/multidimensional.md).
        regions: several media: a sequence of (Medium, inside) pairs, ``inside(x (N, d))
            -> bool mask``; a particle takes the medium of the last region that contains
            it, ``medium`` where none does. Empty (default): one medium, ``medium``.
        interface_form: how the media are coupled (equations_nd.INTERFACE_FORMS;
            read only with ``regions``).
    """

    def __init__(self, particles: ParticleSet, medium: Medium, config: SolverConfig, sources: Sequence = (),
                 structure: str = "auto", source_h_ratio: float = None, regions: Sequence = (),
                 interface_form: str = "riemann"):
        validation.instance("particles", particles, ParticleSet)
        validation.instance("medium", medium, Medium)
        particles.validate()
        self.dim = particles.dim
        self.cfl_limit = check_config_nd(config, self.dim)
        self.config, self.medium, self.particles = config, medium.validate(), particles
        self._assign_media(regions, interface_form)
        validation.choice("structure", structure, STRUCTURES)
        self.kernel = get_kernel(config.kernel)
        self.device = resolve_device(config.device)
        self.scalar = PRECISIONS[config.precision]
        self.h = config.h_ratio * config.dx
        self.radius = self.kernel.radius(self.h)
        self._check_geometry()
        self.sources = tuple(sources)
        self._check_sources()

        t0 = time.perf_counter()
        self.structure = self._build_structure(structure)
        if self.structure.counts.min(initial=1) == 0:
            raise ConfigError("h_ratio", "some particles have no neighbour within the kernel support")
        self.kgc_matrices = self._correct() if config.correction == "kgc" else None
        self._source_weights = [self._weights_of(s, source_h_ratio) for s in self.sources]
        wp.synchronize_device(self.device)
        self.neighbour_time_s = time.perf_counter() - t0
        self._allocate()
        self._prepare()

    # -- set-up -------------------------------------------------------------

    def _assign_media(self, regions, interface_form):
        """rho0_i, c0_i (host float64 (N,)) and the form index (-1: one medium)."""
        n = self.particles.n
        rho0 = np.full(n, self.medium.rho0)
        c0 = np.full(n, self.medium.c0)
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
            mask = np.asarray(inside(self.particles.x), dtype=bool).reshape(-1)
            if mask.shape != (n,):
                raise ConfigError("regions", f"region {k}'s inside() must return {n} booleans, got {mask.shape}")
            rho0[mask], c0[mask] = med.rho0, med.c0
        self.multi = bool(regions)
        self.form = -1
        if self.multi:
            self.form = eqn.INTERFACE_FORMS.index(validation.choice("interface_form", interface_form,
                                                                    eqn.INTERFACE_FORMS))
        self.rho0_i, self.c0_i = rho0, c0
        self.c_max = float(c0.max())
        self.interface_form = interface_form if self.multi else None

    def _check_geometry(self):
        p, box = self.particles, self.particles.box
        span = box.lengths
        if np.any(span < self.radius):
            a = int(np.argmin(span))
            raise ConfigError("box", f"axis {a} is {span[a]:.4g} m long, shorter than the kernel support "
                              f"{self.radius:.4g} m; enlarge the box or refine dx")
        period = box.period()
        if np.any((period > 0.0) & (period <= 2.0 * self.radius)):
            raise ConfigError("box", f"a periodic axis must be longer than two kernel supports "
                              f"({2 * self.radius:.4g} m)")
        lo, hi = np.asarray(box.lo), np.asarray(box.hi)
        tol = 0.5 * p.dx
        if np.any(p.x < lo - tol) or np.any(p.x > hi + tol):
            raise ConfigError("x", "particles must lie inside the box")

    def _check_sources(self):
        if not self.sources:
            return
        from .point_sources import PointSource

        box = self.particles.box
        for k, s in enumerate(self.sources):
            validation.instance("sources", s, PointSource)
            pos = np.asarray(s.position, dtype=np.float64)
            if pos.shape != (self.dim,):
                raise ConfigError("source position", f"source {k} needs {self.dim} coordinates, got {pos.shape[0]}")
            if np.any(pos < np.asarray(box.lo)) or np.any(pos > np.asarray(box.hi)):
                raise ConfigError("source position", f"source {k} at {tuple(pos)} lies outside the domain "
                                  f"[{box.lo}, {box.hi}] m")

    def _build_structure(self, structure: str):
        c, p, m = self.config, self.particles, self.medium
        exact_lattice = p.shape is not None and np.all(p.volume == p.volume[0])
        fully_periodic = all(p.box.periodic)
        lattice_ok = exact_lattice and (c.correction == "none" or fully_periodic)
        if structure == "lattice" and not lattice_ok:
            raise ConfigError("structure", "lattice needs an exact lattice (no jitter), and a fully periodic box "
                              "with the gradient correction; use csr")
        rho_w = self._weight_rho0()  # several media: geometric weights, V_j ∇W
        if structure == "lattice" or (structure == "auto" and lattice_ok and c.neighbours == "hashgrid"):
            return build_lattice(p.shape, p.box.periodic, self.dim, p.dx, float(p.volume[0]), rho_w, self.kernel,
                                 self.h, self.scalar, self.device)
        return build_csr(p.x, p.mass(rho_w), p.box.period(), p.box.lo, p.box.hi, self.kernel, self.h, self.scalar,
                         self.device, search=c.neighbours)

    def _weight_rho0(self) -> float:
        """The density folded into the stored weights: ρ0 with one medium, 1 (volumes only) with several."""
        return 1.0 if self.multi else self.medium.rho0

    def _correct(self) -> np.ndarray:
        """Fold the kernel gradient correction L_i = M_i^-1 into the weights; returns the L_i (N, d, d)."""
        p, st, rho0 = self.particles, self.structure, self._weight_rho0()
        if st.kind == "lattice":  # one moment for the whole periodic lattice
            moment = gradient_moment_nd(self.kernel, self.config.h_ratio, self.dim)  # dimensionless
            lmat = np.linalg.inv(moment)
            st.scale_weights(lmat)
            return np.broadcast_to(lmat, (p.n, self.dim, self.dim))
        offsets, nbr, w = st.host_lists()
        rows = np.repeat(np.arange(p.n), np.diff(offsets))
        xji = p.box.minimum_image(p.x[nbr] - p.x[rows])
        grad = w / rho0  # V_j ∇_i W_ij (m_j = rho0 V_j)
        moment = np.zeros((p.n, self.dim, self.dim))
        np.add.at(moment, rows, grad[:, :, None] * xji[:, None, :])
        if np.any(np.abs(np.linalg.det(moment)) < 1e-12 * np.abs(np.einsum("nii->n", moment)) ** self.dim):
            raise ConfigError("correction", "kgc: the gradient moment is singular on some particle (too few or "
                              "collinear neighbours); raise h_ratio or use correction='none'")
        lmat = np.linalg.inv(moment)
        st.set_weights(np.einsum("kab,kb->ka", lmat[rows], w))
        return lmat

    def _weights_of(self, source, h_ratio):
        """(particle indices, ŵ_i) of a source: W(|x_i - x_s|, h_s) / Σ_k V_k W_ks, Σ_i V_i ŵ_i = 1."""
        p = self.particles
        hs = validation.positive("source_h_ratio", h_ratio if h_ratio is not None else SOURCE_H_RATIO) * p.dx
        r = np.linalg.norm(p.box.minimum_image(p.x - np.asarray(source.position, dtype=np.float64)), axis=1)
        idx = np.nonzero(r < self.kernel.radius(hs))[0]
        w = self.kernel.w(r[idx], hs, dim=self.dim)
        total = float(np.sum(p.volume[idx] * w))
        if idx.size == 0 or total <= 0.0:
            raise ConfigError("source position", f"no particle lies within the source support around "
                              f"{tuple(source.position)}")
        return idx.astype(np.int32), w / total

    def source_weights(self):
        """Per source, (indices, ŵ) as NumPy arrays: the injected distribution (for exact solutions)."""
        return [(i.copy(), w.copy()) for i, w in self._source_weights]

    def _allocate(self):
        p, s, dev, d = self.particles, self.scalar, self.device, self.dim
        vec = wp.types.vector(d, s)
        self._volume = wp.array(p.volume, dtype=s, device=dev)
        self._drho = [wp.zeros(p.n, dtype=s, device=dev), wp.zeros(p.n, dtype=s, device=dev)]
        self._inv_rho = [wp.zeros(p.n, dtype=s, device=dev), wp.zeros(p.n, dtype=s, device=dev)]
        self._pr = wp.zeros(p.n, dtype=s, device=dev)
        self._u = wp.zeros(p.n, dtype=vec, device=dev)
        self._du_dt = wp.zeros(p.n, dtype=vec, device=dev)
        self._u_sync = wp.zeros(p.n, dtype=vec, device=dev)
        self._clock = wp.zeros(2, dtype=wp.int32, device=dev)
        self._work = wp.zeros(1, dtype=wp.float64, device=dev)
        self._good = {"drho": wp.zeros(p.n, dtype=s, device=dev), "u": wp.zeros(p.n, dtype=vec, device=dev),
                      "du_dt": wp.zeros(p.n, dtype=vec, device=dev), "clock": wp.zeros(2, dtype=wp.int32, device=dev)}
        self._energy = wp.zeros(1, dtype=wp.float64, device=dev)
        self._n_bad = wp.zeros(1, dtype=wp.int32, device=dev)
        if self.multi:
            self._rho0_arr = wp.array(self.rho0_i, dtype=s, device=dev)
            self._c0_arr = wp.array(self.c0_i, dtype=s, device=dev)
            self._z_arr = wp.array(self.rho0_i * self.c0_i, dtype=s, device=dev)
        else:  # one medium: the kernels take these arguments but do not read them
            self._rho0_arr = self._c0_arr = self._z_arr = wp.zeros(1, dtype=s, device=dev)
        self._src = []
        if self.sources:
            from .point_sources import source_table

            self._table = wp.array(source_table(self.sources), dtype=wp.float64, device=dev)
            self._src = [(wp.array(i, dtype=wp.int32, device=dev), wp.array(w, dtype=s, device=dev))
                         for i, w in self._source_weights]
        self._cur = 0

    def _prepare(self):
        self.linear = self.config.formulation == "linear"
        self._drift, self._kick = eqn.make_step_kernels(self.structure, self.linear, self.form)
        self._derive, self._sync, self._energy_k = eqn.make_aux_kernels(self.dim, self.scalar, self.form)
        kernels = [self._drift, self._kick, self._derive, self._sync, self._energy_k]
        if self.sources:
            self._inject = eqn.make_inject_kernel(self.scalar, self.form)
            kernels.append(self._inject)
        t0 = time.perf_counter()
        wp.force_load(device=self.device, modules=list({k.module.name: k.module for k in kernels}.values()))
        self.load_time_s = time.perf_counter() - t0
        self.compile_time_s = 0.0

    def memory_bytes(self) -> int:
        """Bytes of device memory held by the arrays the loop uses (structure included)."""
        arrays = [v for v in vars(self).values() if isinstance(v, wp.array)]
        arrays += [a for v in (self._drho, self._inv_rho, list(self._good.values())) for a in v]
        arrays += [a for pair in self._src for a in pair]
        return sum(a.capacity for a in {id(a): a for a in arrays}.values()) + self.structure.nbytes()

    @property
    def neighbour_counts(self) -> np.ndarray:
        """Neighbours per particle (host int array)."""
        return self.structure.counts

    # -- the step -------------------------------------------------------------

    def _launch_drift(self, dt):
        s, m, n = self.scalar, self.medium, self.particles.n
        src, dst = self._cur, 1 - self._cur
        wp.launch(self._drift, n, inputs=[self.structure.arrays, self._drho[src], self._inv_rho[src], self._u,
                                          self._clock, s(m.rho0), s(m.c0), s(dt)],
                  outputs=[self._drho[dst], self._inv_rho[dst], self._pr, self._rho0_arr, self._c0_arr, self._z_arr],
                  device=self.device)
        for k, (idx, wts) in enumerate(self._src):
            wp.launch(self._inject, idx.shape[0],
                      inputs=[idx, wts, self._table, k, self._clock, wp.float64(dt), s(m.rho0), s(m.c0), s(dt),
                              int(self.linear), self._volume],
                      outputs=[self._drho[dst], self._inv_rho[dst], self._pr, self._work, self._rho0_arr,
                               self._c0_arr], device=self.device)
        self._cur = dst

    def _kick_aux(self):
        # what the form's momentum summand reads of particle j besides p (see equations_nd)
        return {eqn.PAPER: self._rho0_arr, eqn.HU_ADAMS: self._inv_rho[self._cur]}.get(self.form, self._z_arr)

    def _launch_kick(self, kick):
        wp.launch(self._kick, self.particles.n, inputs=[self.structure.arrays, self._pr, self._clock,
                                                         self.scalar(kick)],
                  outputs=[self._u, self._du_dt, self._inv_rho[self._cur], self._kick_aux()], device=self.device)

    def _step(self, dt):
        self._launch_drift(dt)
        self._launch_kick(dt)

    # -- state in and out -----------------------------------------------------

    def _initial_state(self, initial):
        n, d = self.particles.n, self.dim
        if initial is None:
            return np.zeros(n), np.zeros((n, d))
        try:
            drho0, u0 = initial
        except (TypeError, ValueError):
            raise ConfigError("initial", "must be a pair (drho0, u0) of arrays of shapes (N,) and (N, d)") from None
        out = []
        for name, a, shape in (("drho0", drho0, (n,)), ("u0", u0, (n, d))):
            try:
                a = np.array(a, dtype=np.float64).reshape(shape)
            except (TypeError, ValueError):
                raise ConfigError(f"initial {name}", f"must be an array of shape {shape}") from None
            if not np.all(np.isfinite(a)):
                raise ConfigError(f"initial {name}", "must be finite")
            out.append(a)
        if np.any(self.rho0_i + out[0] <= 0.0):
            raise ConfigError("initial drho0", f"must keep rho0 + drho0 > 0 (rho0 = {self.rho0_i.min()})")
        return out[0], out[1]

    def _start(self, dt, initial):
        """t = 0: δρ^0, u^0 from ``initial``; then u^{1/2} = u^0 + dt/2 a^0."""
        drho0, u0 = initial
        s, m, dev = self.scalar, self.medium, self.device
        vec = wp.types.vector(self.dim, s)
        self._cur = 0
        self._drho[0].assign(wp.array(drho0, dtype=s, device=dev))
        wp.launch(self._derive, self.particles.n, inputs=[self._drho[0], s(m.rho0), s(m.c0), int(self.linear)],
                  outputs=[self._inv_rho[0], self._pr, self._rho0_arr, self._c0_arr], device=dev)
        self._u.assign(wp.array(u0, dtype=vec, device=dev))
        self._clock.zero_()
        self._work.zero_()
        self._launch_kick(0.5 * dt)

    def _synchronise(self, dt):
        wp.launch(self._sync, self.particles.n, inputs=[self._u, self._du_dt, self.scalar(0.5 * dt)],
                  outputs=[self._u_sync], device=self.device)

    def snapshot(self, dt) -> SnapshotND:
        """The current state on the host (u synchronised to δρ's time level)."""
        self._synchronise(dt)
        step = int(self._clock.numpy()[0])
        drho = self._drho[self._cur].numpy().astype(np.float64)
        u = self._u_sync.numpy().astype(np.float64).reshape(-1, self.dim)
        p = self.c0_i**2 * drho if self.multi else self.medium.c0**2 * drho
        return SnapshotND(step, step * dt, self.particles.x, drho, p, u)

    def energy(self, dt) -> tuple:
        """(acoustic energy in J (per unit length in 2D, area in 1D), number of non-finite values)."""
        self._energy.zero_()
        self._n_bad.zero_()
        s, m = self.scalar, self.medium
        self._synchronise(dt)
        chunks = (self.particles.n + eqn.ENERGY_CHUNK - 1) // eqn.ENERGY_CHUNK
        wp.launch(self._energy_k, chunks, inputs=[self._drho[self._cur], self._u_sync, self._volume, s(m.rho0),
                                                   s(m.c0)],
                  outputs=[self._energy, self._n_bad, self._rho0_arr, self._c0_arr], device=self.device)
        return float(self._energy.numpy()[0]), int(self._n_bad.numpy()[0])

    def _keep_good(self):
        g = self._good
        wp.copy(g["drho"], self._drho[self._cur])
        wp.copy(g["u"], self._u)
        wp.copy(g["du_dt"], self._du_dt)
        wp.copy(g["clock"], self._clock)

    def _good_snapshot(self, dt) -> SnapshotND:
        g, cur = self._good, self._cur
        wp.copy(self._drho[cur], g["drho"])
        wp.copy(self._u, g["u"])
        wp.copy(self._du_dt, g["du_dt"])
        wp.copy(self._clock, g["clock"])
        return self.snapshot(dt)

    # -- the loop -------------------------------------------------------------

    def time_step(self, t_end: float) -> tuple:
        """(dt, n_steps): the largest dt <= cfl h / c0 that divides t_end into whole steps (c0 of the fastest
        medium)."""
        dt_max = self.config.cfl * self.h / (self.c_max if self.multi else self.medium.c0)
        n_steps = max(1, int(math.ceil(t_end / dt_max - 1e-9)))
        return t_end / n_steps, n_steps

    def run(self, t_end: float, initial: Optional[tuple] = None, on_check=None) -> SnapshotND:
        """Advance from t = 0 to ``t_end`` (s); returns the final :class:`SnapshotND`.

        ``initial`` = (δρ0 kg/m^3 (N,), u0 m/s (N, d)) or None (rest). Raises
        :class:`SimulationDiverged` with the last state that passed the guard.
        Sets ``wall_time_s`` (stepping and checks), ``compile_time_s``, ``dt``, ``n_steps``.
        """
        t_end = validation.positive("t_end", t_end)
        initial = self._initial_state(initial)
        dt, n_steps = self.time_step(t_end)
        self.dt, self.n_steps = dt, n_steps
        interval = self.config.check_interval or max(2, n_steps // 50)
        interval += interval % 2  # even: the δρ buffers are back in place after a chunk
        t0 = time.perf_counter()
        self._start(dt, initial)
        graph = None
        chunk = min(interval, n_steps)
        chunk -= chunk % 2
        if self.config.graph and chunk >= 2:
            with wp.ScopedCapture(device=self.device, force_module_load=True) as cap:
                for _ in range(chunk):
                    self._step(dt)
            graph = cap.graph
            wp.capture_launch(graph)  # a new graph's first replay is slow: once, untimed
        else:
            self._step(dt)
        self._start(dt, initial)
        wp.synchronize_device(self.device)
        self.compile_time_s = time.perf_counter() - t0

        e0, _ = self.energy(dt)
        self._keep_good()
        done = 0
        t_wall, t_cpu = time.perf_counter(), time.process_time()
        limit = self.config.energy_growth_limit
        while done < n_steps:
            todo = min(chunk if graph is not None else interval, n_steps - done)
            if graph is not None and todo == chunk:
                wp.capture_launch(graph)
            else:
                for _ in range(todo):
                    self._step(dt)
            done += todo
            energy, bad = self.energy(dt)
            supplied = e0 + float(self._work.numpy()[0])
            if bad or not math.isfinite(energy) or energy > limit * supplied + 1e-300:
                self.wall_time_s = time.perf_counter() - t_wall
                what = (f"{bad} non-finite values of δρ or u" if bad or not math.isfinite(energy) else
                        f"acoustic energy {energy:.4g} J exceeds {limit:g} x the {supplied:.4g} J the initial "
                        f"state and the sources supplied")
                raise SimulationDiverged(done, done * dt, what, partial=self._good_snapshot(dt))
            if done < n_steps:
                self._keep_good()
            if on_check is not None:
                on_check(done, n_steps)
        wp.synchronize_device(self.device)
        self.wall_time_s = time.perf_counter() - t_wall
        # the process's CPU time over the same span: on a CPU device, the core's own work, which
        # other load on a shared machine does not inflate as it does the wall time
        self.cpu_time_s = time.process_time() - t_cpu
        return self.snapshot(dt)
