"""Moving rigid walls on the device: fixed fluid particles, a wall that moves through them.

Formulation (docs/moving_walls.md says why this one). The particles are a lattice along the wall's
axis and never move; the neighbour structure is built once over all of them, those the wall will
sweep included. What moves is the wall, X(t) (model/wall_paths.py), and with it the role of each
particle, decided on the device from X at the particle's time level (δρ at whole steps t^n, u at
half steps t^{n+1/2}):

* fluid — on the fluid side, ξ = n·(x - X) > 0 (n the unit normal into the fluid): the equations;
* ghost — covered, within r_g (one kernel support and a spacing) behind the wall: its state is the
  fluid's continued across the wall, which is what the mirror particles of a fixed wall hold: at the
  depth -ξ behind the wall, the fluid's state interpolated at the mirror point ζ = -ξ in front of it,

      u_n,g = 2 V_n - u_n(ζ),   u_t,g = u_t(ζ),   δρ_g = δρ(ζ) + 2 G ξ,

  the normal velocity odd about the wall's velocity V (so u_n = V on the wall) and δρ continued
  with the wall's normal gradient G = ∂δρ/∂ξ, which a moving wall does not zero: ρ0 ∂u_n/∂t = -∂p/∂n,
  and along the wall d/dt u_n(X(t), t) = A (its acceleration), so ∂u_n/∂t = A - V ∂u_n/∂n there and

      G = -(ρ0 / c0²) (A_n - V_n S),   S = ∂u_n/∂n at the wall

  (S from the quadratic through (0, V_n) and the first two interpolation nodes, from the last kick);
* on the wall — fluid, but nearer it than dx/2: the continuation at its own ξ too (the nodes and their
  images on either side of it): left to the equations, such a particle drifts from u_n = V while a
  slowly moving wall lingers over it (docs/moving_walls.md);
* covered deeper than r_g: at rest, no fluid particle reaches it;
* uncovered — fluid now, covered at the previous time level of its field: it joins the fluid with
  its state interpolated at its own position from its neighbours: the old fluid beyond it and their
  mirror images (the same continuation), not its own previous value.

The interpolation is the cubic Lagrange polynomial through the four nodes nearest to ζ of the node
set {fluid particles with ξ >= dx/2 that were fluid at the previous level} ∪ {their mirror images
at -ξ with the continued values}; nodes closer than dx/2 to the wall are skipped, so no two nodes
are nearer than dx. Every thread reads only old fluid particles and writes only covered or newly
uncovered ones: one launch per half step, no race. In d > 1 the wall is a plane x[axis] = X(t) and
each lattice line along the axis is one row of this 1D construction (the continuation along the
normal), so the plane wall comes out in any d on a full lattice.

The energy the wall does on the fluid, Σ |p_w V_n| dt per line (times its cross-section dx^{d-1}, p_w
the continued pressure on the wall), is added to the state's ``work`` (the guard's bound); the
covered particles' volumes are set to 0 in the state's ``volume`` (what the energy sums), the fluid's
to V_i: the energy is the fluid's.

Tables: X, V, A along the axis at t = k dt/2 (k = 0 .. 2 n_steps + 2), tabulated on the host before the
run (:meth:`MovingWalls.set_time_step`) and read at row 2 clock[1] (after a drift) and 2 clock[0] + 1
(after a kick): no host round trip, a CUDA graph replays it. Refused in one line: |M| >= 1, a wall
whose covered band or interpolation stencil leaves the particles, reaches a layer or the far end
(``motion``); particles not a lattice along the axis, several media, fixed walls or zones with it.
"""


import math
from typing import Sequence

import numpy as np
import warp as wp

from warp_acoustics.errors import ConfigError
from warp_acoustics.model.wall_paths import MovingWall, check_wall_mach
from warp_acoustics.solver.boundary_kernels import medium_store

#: fluid particles nearer the wall than dx/2 take the continuation too (1) or evolve by the equations (0)
SLAVE = 1
#: interpolation nodes ahead of the wall beyond r_g that the rows must hold
STENCIL = 4


@wp.func
def lagrange4(z: wp.float64, x0: wp.float64, x1: wp.float64, x2: wp.float64, x3: wp.float64,
              f0: wp.float64, f1: wp.float64, f2: wp.float64, f3: wp.float64) -> wp.float64:
    """The cubic through (x_m, f_m), m = 0..3, at z."""
    l0 = (z - x1) * (z - x2) * (z - x3) / ((x0 - x1) * (x0 - x2) * (x0 - x3))
    l1 = (z - x0) * (z - x2) * (z - x3) / ((x1 - x0) * (x1 - x2) * (x1 - x3))
    l2 = (z - x0) * (z - x1) * (z - x3) / ((x2 - x0) * (x2 - x1) * (x2 - x3))
    l3 = (z - x0) * (z - x1) * (z - x2) / ((x3 - x0) * (x3 - x1) * (x3 - x2))
    return l0 * f0 + l1 * f1 + l2 * f2 + l3 * f3


@wp.func
def first_at_least(c: wp.float64, dx: wp.float64, d: wp.float64) -> int:
    """The smallest n with c + n dx >= d."""
    return int(wp.ceil((d - c) / dx - wp.float64(1e-9)))


@wp.func
def first_beyond(c: wp.float64, dx: wp.float64) -> int:
    """The smallest n with c + n dx > 0."""
    return int(wp.floor(-c / dx + wp.float64(1e-9))) + 1


@wp.func
def window(zeta: wp.float64, xi0: wp.float64, dx: wp.float64) -> int:
    """The first of the four nodes (m = -2, -1 images, m >= 0 fluid) nearest to zeta >= 0."""
    if zeta < xi0:
        return -2
    return int(wp.floor((zeta - xi0) / dx)) - 1


def make_kernels(dim: int, scalar) -> tuple:
    """(density, velocity) kernels of the moving walls for vectors of ``dim`` components of ``scalar``, cached."""
    key = (dim, scalar)
    if key in _KERNELS:
        return _KERNELS[key]
    s = scalar
    vec = wp.types.vector(dim, s)
    MEDIUM, store = medium_store(scalar, -1)
    f64 = wp.float64

    @wp.func
    def node_density(rows: wp.array2d(dtype=wp.int32), line: int, n0: int, m: int, dir: int, c: f64, dx: f64,
                     g: f64, drho: wp.array(dtype=s)) -> wp.vec2d:
        """(ξ, δρ) of node m: fluid node n0 + m (m >= 0) or the image of node n0 - m - 1 (m < 0)."""
        mm = m
        sign = f64(1.0)
        if m < 0:
            mm = -m - 1
            sign = f64(-1.0)
        n = n0 + mm
        xi = c + f64(n) * dx
        v = f64(drho[rows[line, dir * n]])
        if m < 0:
            v = v - f64(2.0) * xi * g
        return wp.vec2d(sign * xi, v)

    @wp.func
    def extended_density(rows: wp.array2d(dtype=wp.int32), line: int, n0: int, dir: int, c: f64, dx: f64, g: f64,
                         zeta: f64, drho: wp.array(dtype=s)) -> f64:
        """δρ continued across the wall, at ζ >= 0 in front of it (nodes from n0)."""
        m0 = window(zeta, c + f64(n0) * dx, dx)
        a = node_density(rows, line, n0, m0, dir, c, dx, g, drho)
        b = node_density(rows, line, n0, m0 + 1, dir, c, dx, g, drho)
        e = node_density(rows, line, n0, m0 + 2, dir, c, dx, g, drho)
        h = node_density(rows, line, n0, m0 + 3, dir, c, dx, g, drho)
        return lagrange4(zeta, a[0], b[0], e[0], h[0], a[1], b[1], e[1], h[1])

    @wp.func
    def node_velocity(rows: wp.array2d(dtype=wp.int32), line: int, n0: int, m: int, dir: int, c: f64, dx: f64,
                      axis: int, v_wall: f64, u: wp.array(dtype=vec)) -> vec:
        """u of node m (fluid, or the image: normal component 2 V - u_n, tangential kept)."""
        mm = m
        if m < 0:
            mm = -m - 1
        val = u[rows[line, dir * (n0 + mm)]]
        if m < 0:
            val[axis] = s(f64(2.0) * v_wall) - val[axis]
        return val

    @wp.func
    def node_xi(n0: int, m: int, c: f64, dx: f64) -> f64:
        if m < 0:
            return -(c + f64(n0 - m - 1) * dx)
        return c + f64(n0 + m) * dx

    @wp.func
    def extended_velocity(rows: wp.array2d(dtype=wp.int32), line: int, n0: int, dir: int, c: f64, dx: f64,
                          axis: int, v_wall: f64, zeta: f64, u: wp.array(dtype=vec)) -> vec:
        """u continued across the wall, at ζ >= 0 in front of it (nodes from n0), per component."""
        m0 = window(zeta, c + f64(n0) * dx, dx)
        out = vec()
        x0 = node_xi(n0, m0, c, dx)
        x1 = node_xi(n0, m0 + 1, c, dx)
        x2 = node_xi(n0, m0 + 2, c, dx)
        x3 = node_xi(n0, m0 + 3, c, dx)
        u0 = node_velocity(rows, line, n0, m0, dir, c, dx, axis, v_wall, u)
        u1 = node_velocity(rows, line, n0, m0 + 1, dir, c, dx, axis, v_wall, u)
        u2 = node_velocity(rows, line, n0, m0 + 2, dir, c, dx, axis, v_wall, u)
        u3 = node_velocity(rows, line, n0, m0 + 3, dir, c, dx, axis, v_wall, u)
        for q in range(dim):
            out[q] = s(lagrange4(zeta, x0, x1, x2, x3, f64(u0[q]), f64(u1[q]), f64(u2[q]), f64(u3[q])))
        return out

    @wp.kernel(module="unique")
    def density(rows: wp.array2d(dtype=wp.int32), k_lo: int, x0: f64, dx: f64, dir: int, axis: int,
                table: wp.array2d(dtype=f64), clock: wp.array(dtype=wp.int32), slope: wp.array(dtype=f64),
                r_ghost: f64, gradient: int, slave: int, rho0: MEDIUM, c0: MEDIUM, linear: int, dt: f64, area: f64,
                vol0: wp.array(dtype=s), drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s),
                pr: wp.array(dtype=s), volume: wp.array(dtype=s), work: wp.array(dtype=f64),
                wall_p: wp.array(dtype=f64)):
        """δρ at t^{clock[1]}: ghosts continued, uncovered particles interpolated, the deep covered at rest
        (module doc); thread (line, k_lo + kk); thread (line, 0) also writes the wall's pressure p_w on the
        line (the continuation at ζ = 0) into ``wall_p``."""
        line, kk = wp.tid()
        k = k_lo + kk
        row = 2 * clock[1]
        prev = wp.max(row - 2, 0)
        X = table[row, 0]
        c = f64(dir) * (x0 - X)  # ξ of node n is c + n dx, n = dir k
        cp = f64(dir) * (x0 - table[prev, 0])
        g = f64(0.0)
        if gradient != 0:
            g = -f64(rho0) / (f64(c0) * f64(c0)) * f64(dir) * (table[row, 2] - table[row, 1] * slope[line])
        n_old = first_beyond(cp, dx)
        n0 = wp.max(first_at_least(c, dx, f64(0.5) * dx), n_old)
        n = dir * k
        xi = c + f64(n) * dx
        j = rows[line, k]
        if kk == 0:  # the wall's pressure; its |work| over the step on this line (the guard's bound)
            pw = f64(c0) * f64(c0) * extended_density(rows, line, n0, dir, c, dx, g, f64(0.0), drho)
            wall_p[line] = pw
            if row > 0:
                wp.atomic_add(work, 0, wp.abs(pw * table[row, 1]) * dt * area)
        if xi <= f64(0.0):
            volume[j] = s(0.0)
            d = f64(0.0)
            if -xi < r_ghost:
                d = extended_density(rows, line, n0, dir, c, dx, g, -xi, drho) + f64(2.0) * g * xi
            store(j, s(d), rho0, c0, linear, drho, inv_rho, pr)
        else:
            volume[j] = vol0[j]
            if cp + f64(n) * dx <= f64(0.0):  # uncovered: from its neighbours
                d = extended_density(rows, line, wp.max(n + 1, n_old), dir, c, dx, g, xi, drho)
                store(j, s(d), rho0, c0, linear, drho, inv_rho, pr)
            elif xi < f64(0.5) * dx and slave != 0:  # on the wall: the continuation between the nodes and their images
                d = extended_density(rows, line, n0, dir, c, dx, g, xi, drho)
                store(j, s(d), rho0, c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def velocity(rows: wp.array2d(dtype=wp.int32), k_lo: int, x0: f64, dx: f64, dir: int, axis: int,
                 table: wp.array2d(dtype=f64), clock: wp.array(dtype=wp.int32), r_ghost: f64, slave: int,
                 u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec), slope: wp.array(dtype=f64)):
        """u at t^{clock[0] + 1/2}: ghosts continued (u_n odd about V), uncovered particles interpolated, the deep
        covered at rest; thread (line, 0) also writes the wall's S = ∂u_n/∂n for the next drift."""
        line, kk = wp.tid()
        k = k_lo + kk
        row = 2 * clock[0] + 1
        prev = wp.max(row - 2, 0)
        X = table[row, 0]
        v = table[row, 1]
        c = f64(dir) * (x0 - X)
        cp = f64(dir) * (x0 - table[prev, 0])
        n_old = first_beyond(cp, dx)
        n0 = wp.max(first_at_least(c, dx, f64(0.5) * dx), n_old)
        n = dir * k
        xi = c + f64(n) * dx
        j = rows[line, k]
        if kk == 0:  # S: the quadratic through (0, V), (ξ_a, u_a), (ξ_b, u_b), differentiated at the wall, along x
            ta = c + f64(n0) * dx
            tb = ta + dx
            ua = f64(u[rows[line, dir * n0]][axis])
            ub = f64(u[rows[line, dir * (n0 + 1)]][axis])
            dudxi = -(ta + tb) / (ta * tb) * v - tb / (ta * (ta - tb)) * ua - ta / (tb * (tb - ta)) * ub
            slope[line] = f64(dir) * dudxi
        if xi <= f64(0.0):
            w = vec()
            if -xi < r_ghost:
                w = extended_velocity(rows, line, n0, dir, c, dx, axis, v, -xi, u)
                w[axis] = s(f64(2.0) * v) - w[axis]
            u[j] = w
            du_dt[j] = vec()
        elif cp + f64(n) * dx <= f64(0.0):  # uncovered: from its neighbours
            u[j] = extended_velocity(rows, line, wp.max(n + 1, n_old), dir, c, dx, axis, v, xi, u)
        elif xi < f64(0.5) * dx and slave != 0:  # on the wall: the continuation
            u[j] = extended_velocity(rows, line, n0, dir, c, dx, axis, v, xi, u)

    _KERNELS[key] = (density, velocity)
    return _KERNELS[key]


_KERNELS = {}


def split_walls(walls: Sequence) -> tuple:
    """(fixed walls, moving walls) of a Simulation's ``walls``."""
    moving = tuple(w for w in walls if isinstance(w, MovingWall))
    return tuple(w for w in walls if not isinstance(w, MovingWall)), moving


def check_scene(moving: Sequence, fixed_walls: Sequence, zones: Sequence, sources: Sequence, multi: bool,
                host_only: bool, c0: float) -> None:
    """What a run with moving walls cannot have, refused in one line."""
    if not moving:
        return
    for w in moving:
        check_wall_mach(w, c0)
    if host_only:
        raise ConfigError("walls", "a moving wall runs on one rank (the covered band moves across the ranks' slabs)")
    if multi:
        raise ConfigError("regions", "a moving wall takes one medium (its ghosts continue one medium's field)")
    if len(sources):
        raise ConfigError("sources", "a moving wall runs without point sources (the wall may cover their support)")
    if len(fixed_walls) or len(zones):
        raise ConfigError("walls", "a moving wall runs without fixed walls or source zones (their ghosts and zones "
                          "are placed once, against particles a moving wall may cover)")
    axes = [(w.axis, w.side) for w in moving]
    if len(set(axes)) != len(axes):
        raise ConfigError("walls", "at most one moving wall per axis and side")


def lattice_rows(x: np.ndarray, dx: float, axis: int) -> tuple:
    """(rows (L, K) int32: the particles of each lattice line along ``axis`` in increasing x[axis], x0: the axis
    coordinate of column 0); ConfigError naming ``particles`` unless ``x`` (N, d) is a full lattice along it."""
    n, d = x.shape
    if axis >= d:
        raise ConfigError("wall axis", f"{axis} does not exist in {d} dimension(s)")
    x0 = float(x[:, axis].min())
    q = (x[:, axis] - x0) / dx
    k = np.rint(q).astype(np.int64)
    if np.max(np.abs(q - k), initial=0.0) > 1e-6:
        raise ConfigError("particles", "a moving wall needs the particles on a lattice of spacing dx along its axis")
    others = np.delete(x, axis, axis=1)
    if d > 1:
        _, line = np.unique(np.round(others / dx, 6), axis=0, return_inverse=True)
        line = line.reshape(-1)
    else:
        line = np.zeros(n, dtype=np.int64)
    n_lines, n_k = int(line.max()) + 1, int(k.max()) + 1
    rows = np.full((n_lines, n_k), -1, dtype=np.int64)
    rows[line, k] = np.arange(n)
    if np.any(rows < 0) or n_lines * n_k != n:
        raise ConfigError("particles", "a moving wall needs a full lattice: every line along its axis complete")
    return rows.astype(np.int32), x0


class MovingWalls:
    """The moving walls of a run on the device (module doc).

    Args:
        walls: model/wall_paths.MovingWall s.   x: (N, d) m, the particles; volume (N,) m^d.
        dx: the lattice spacing, m.   radius: the kernel's support radius, m.
        box: the domain (geometry.Box).   layers: boundaries.Layer s the wall's band may not reach.
        rho0, c0: the medium.   scalar, device: the run's.   linear: the linearised rates.
    Each wall's ``gradient`` says whether δρ is continued with the wall's gradient G (module doc) or evenly.
    """

    def __init__(self, walls: Sequence, x: np.ndarray, volume: np.ndarray, dx: float, radius: float, box,
                 layers: Sequence, rho0: float, c0: float, scalar, device, linear: bool):
        self.walls = list(walls)
        self.x, self.dx, self.radius, self.box, self.layers = np.asarray(x, np.float64), float(dx), float(radius), box, \
            tuple(layers)
        n, self.dim = self.x.shape
        self.rho0, self.c0, self.scalar, self.device, self.linear = rho0, c0, scalar, device, bool(linear)
        self.r_ghost = self.radius + self.dx
        self.density_kernel, self.velocity_kernel = make_kernels(self.dim, scalar)
        self.vol0 = wp.array(np.asarray(volume), dtype=scalar, device=device)
        self.parts = []
        for w in self.walls:
            rows, x0 = lattice_rows(self.x, self.dx, w.axis)
            dir_ = w.into_fluid
            self.parts.append(dict(wall=w, rows_host=rows, x0=x0, dir=dir_,
                                   rows=wp.array(rows, dtype=wp.int32, device=device),
                                   slope=wp.zeros(rows.shape[0], dtype=wp.float64, device=device),
                                   wall_p=wp.zeros(rows.shape[0], dtype=wp.float64, device=device),
                                   area=self.dx ** (self.dim - 1)))
        self.tables = None

    def kernel_list(self) -> list:
        return [self.density_kernel, self.velocity_kernel]

    def device_arrays(self) -> list:
        out = [self.vol0]
        for p in self.parts:
            out += [p["rows"], p["slope"], p["wall_p"]] + ([p["table"]] if "table" in p else [])
        return out

    def named(self) -> dict:
        """What a checkpoint holds of this part: each wall's S = ∂u_n/∂n per line (``moving_wall_slope_k``),
        which the next drift reads (the roles and the volumes follow from the clock)."""
        return {f"moving_wall_slope_{k}": p["slope"] for k, p in enumerate(self.parts)}

    def set_time_step(self, dt: float, n_steps: int) -> None:
        """Tabulate each wall's X, V, A at t = k dt/2, check where it goes (:func:`check_reach`) and pick the
        window of lattice columns its band and stencil can touch."""
        t = 0.5 * dt * np.arange(2 * n_steps + 3, dtype=np.float64)
        for k, p in enumerate(self.parts):
            w = p["wall"]
            X, V, A = w.position_at(t), w.velocity_at(t), w.acceleration_at(t)
            lo, hi = self.check_reach(k, w, t, X, p["x0"], p["rows_host"].shape[1])
            p["k_lo"], p["k_n"] = lo, hi - lo + 1
            p["table"] = wp.array(np.stack([X, V, A], axis=1), dtype=wp.float64, device=self.device)
        self.tables = True

    def check_reach(self, k: int, w: MovingWall, t: np.ndarray, X: np.ndarray, x0: float, n_k: int) -> tuple:
        """The column window (lo, hi) of wall ``k``; ConfigError naming ``motion`` where its covered band (r_g behind
        it) or its stencil (r_g + 4 dx ahead) leaves the particles or reaches a layer, with the first time."""
        dx, dir_ = self.dx, w.into_fluid
        behind = X - dir_ * (self.r_ghost + dx)
        ahead = X + dir_ * (self.r_ghost + STENCIL * dx)
        x_end = x0 + (n_k - 1) * dx

        def refuse(bad, what):
            i = int(np.argmax(bad))
            raise ConfigError("motion", f"moving wall {k} {what} at t = {t[i]:.6g} s (wall at {X[i]:.6g} m); "
                              f"shorten t_end, reduce the displacement or lengthen the domain")

        for edge in (behind, ahead):
            bad = (edge < x0 - 1e-9 * dx) | (edge > x_end + 1e-9 * dx)
            if np.any(bad):
                refuse(bad, "takes its ghosts or stencil past the end of the particles")
        for layer in self.layers:
            if layer.axis != w.axis:
                continue
            depth = (1 if layer.side == "high" else -1) * (ahead - layer.start)
            if np.any(depth > 0.0):
                refuse(depth > 0.0, f"reaches the layer from {layer.start} m")
        # the window: every column from the covered end of the lattice to the farthest stencil node
        if dir_ > 0:
            return 0, min(int(math.ceil((ahead.max() - x0) / dx)) + 1, n_k - 1)
        return max(int(math.floor((ahead.min() - x0) / dx)) - 1, 0), n_k - 1

    def _density_inputs(self, p, st, buf, dt):
        w = p["wall"]
        return [p["rows"], p["k_lo"], wp.float64(p["x0"]), wp.float64(self.dx), p["dir"], w.axis, p["table"], st.clock,
                p["slope"], wp.float64(self.r_ghost), int(bool(w.gradient)), SLAVE, st.scalar(self.rho0), st.scalar(self.c0),
                int(self.linear), wp.float64(dt), wp.float64(p["area"]), self.vol0]

    def density(self, st, buf: int, dt: float) -> None:
        """After the drift to t^{clock[1]} (δρ in buffer ``buf``), and at t = 0: the walls' share of δρ."""
        for p in self.parts:
            wp.launch(self.density_kernel, (p["rows_host"].shape[0], p["k_n"]),
                      inputs=self._density_inputs(p, st, buf, dt),
                      outputs=[st.drho[buf], st.inv_rho[buf], st.pr, st.volume, st.work, p["wall_p"]],
                      device=self.device)

    def velocity(self, st) -> None:
        """After a kick (u at t^{clock[0] + 1/2}): the walls' share of u (and their S for the next drift)."""
        for p in self.parts:
            w = p["wall"]
            wp.launch(self.velocity_kernel, (p["rows_host"].shape[0], p["k_n"]),
                      inputs=[p["rows"], p["k_lo"], wp.float64(p["x0"]), wp.float64(self.dx), p["dir"], w.axis,
                              p["table"], st.clock, wp.float64(self.r_ghost), SLAVE],
                      outputs=[st.u, st.du_dt, p["slope"]], device=self.device)

    def wall_pressure(self) -> list:
        """Per wall, (L,) float64 Pa: p_w, the continued pressure on the wall on each lattice line along its axis
        at the time level of the last drift (t^{clock[1]}; at t = 0 after :meth:`density` at the start) — the
        pressure the wall's ghosts hold the fluid to there, what its work Σ p_w V dt is made of
        (analysis/wall_energy.py)."""
        return [p["wall_p"].numpy().copy() for p in self.parts]

    def fluid_mask(self, t: float) -> np.ndarray:
        """(N,) bool: the particles on every moving wall's fluid side at time ``t`` (s)."""
        keep = np.ones(self.x.shape[0], dtype=bool)
        for p in self.parts:
            w = p["wall"]
            X = float(w.position_at(np.array([t]))[0])
            keep &= w.into_fluid * (self.x[:, w.axis] - X) > 0.0
        return keep
