"""Moving point sources on the device: the injection weights follow the source every step.

A source on a path (model/source_paths.py) is injected like a fixed one (solver/step_kernels.py's
``inject``: δρ_i += dt ρ0 Q(t^n + dt/2) ŵ_i after the drift n -> n+1), but its normalised weights

    ŵ_i(t) = F(|x_i - X(t)| / h_s) / Σ_k V_k F(|x_k - X(t)| / h_s),   Σ_i V_i ŵ_i = 1,

(F the kernel's shape, W = σ_d / h_s^d F; σ_d / h_s^d cancels) are re-evaluated around the
current position X(t^n + dt/2) in every step, on the device: one thread per source walks the
particles a ``wp.HashGrid`` (built once over the fixed particles) offers within the support
r_s = support h_s (periodic axes: the images of the query point too), sums the normaliser in
that order (deterministic: the same run gives the same bits) and writes the particles' indices
and ŵ; then the injection runs over them. The path is tabulated on the host before the run,
X(t^n + dt/2) for n = 0 .. n_steps - 1 (line, circle and function paths alike), and the kernel
reads row ``clock[0]`` of it: no host round trip per step, and a CUDA graph replays it.

The table's checks (:func:`check_path`): the support never leaves the box on an open axis, never
reaches a damping layer or the PML, never crosses a wall, and always holds a particle; each refusal
names the parameter (``path``) and the first time it happens, in one line.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import warp as wp

from warp_acoustics.errors import ConfigError
from warp_acoustics.model.point_sources import source_table, source_strength
from warp_acoustics.model.source_paths import FunctionPath, check_mach
from warp_acoustics.solver.step_kernels import inject_one, inject_one_media
from warp_acoustics.structures.csr import grid_dims


@wp.func
def kernel_shape(kind: int, dim: int, q: wp.float64) -> wp.float64:
    """F(q) of kernel ``kind`` (physics/kernels.py's shapes) in float64; 0 outside the support."""
    zero = wp.float64(0.0)
    one = wp.float64(1.0)
    two = wp.float64(2.0)
    three = wp.float64(3.0)
    if kind == 0:  # cubic spline
        if q < one:
            return one - wp.float64(1.5) * q * q + wp.float64(0.75) * q * q * q
        if q < two:
            b = two - q
            return wp.float64(0.25) * b * b * b
        return zero
    if kind == 1:  # quintic spline
        if q >= three:
            return zero
        a = three - q
        s = a * a * a * a * a
        if q < two:
            b = two - q
            s = s - wp.float64(6.0) * b * b * b * b * b
        if q < one:
            c = one - q
            s = s + wp.float64(15.0) * c * c * c * c * c
        return s
    if q >= two:
        return zero
    a = one - wp.float64(0.5) * q
    if kind == 2:  # Wendland C2
        if dim == 1:
            return a * a * a * (wp.float64(1.5) * q + one)
        return a * a * a * a * (two * q + one)
    if dim == 1:  # Wendland C4
        return a * a * a * a * a * (two * q * q + wp.float64(2.5) * q + one)
    return a * a * a * a * a * a * (wp.float64(35.0) / wp.float64(12.0) * q * q + three * q + one)


@wp.kernel
def follow(grid: wp.uint64, points: wp.array(dtype=wp.vec3d), volume: wp.array(dtype=wp.float64),
           path: wp.array(dtype=wp.vec3d), clock: wp.array(dtype=wp.int32), kind: int, dim: int,
           inv_hs: wp.float64, rs: wp.float64, lo: wp.vec3d, hi: wp.vec3d, period: wp.vec3d,
           idx: wp.array(dtype=wp.int32), raw: wp.array(dtype=wp.float64), count: wp.array(dtype=wp.int32),
           where: wp.array(dtype=wp.vec3d)):
    """One thread: the particles within r_s of X = path[clock[0]] (and its periodic images) and their
    normalised weights ŵ = F / Σ V F, written to idx, raw (ŵ, float64) and count; ``where`` = X."""
    n = wp.min(clock[0], path.shape[0] - 1)
    x = path[n]
    where[0] = x
    cap = idx.shape[0]
    k = int(0)
    total = wp.float64(0.0)
    r2 = rs * rs
    for sx in range(-1, 2):
        for sy in range(-1, 2):
            for sz in range(-1, 2):
                shift = wp.vec3d(wp.float64(sx) * period[0], wp.float64(sy) * period[1],
                                 wp.float64(sz) * period[2])
                ok = True
                for c in range(3):
                    s = sx
                    if c == 1:
                        s = sy
                    if c == 2:
                        s = sz
                    if s != 0:
                        if period[c] <= wp.float64(0.0):
                            ok = False
                        elif s > 0 and x[c] - lo[c] >= rs:
                            ok = False
                        elif s < 0 and hi[c] - x[c] >= rs:
                            ok = False
                if ok:
                    q = x + shift
                    for j in wp.hash_grid_query(grid, q, rs):
                        d = points[j] - q
                        dd = wp.dot(d, d)
                        if dd < r2:
                            f = kernel_shape(kind, dim, wp.sqrt(dd) * inv_hs)
                            if f > wp.float64(0.0) and k < cap:
                                idx[k] = j
                                raw[k] = f
                                total += volume[j] * f
                                k += 1
    for m in range(k):
        raw[m] = raw[m] / total
    count[0] = k


_INJECT = {}


def make_inject_kernel(scalar, form: int = -1):
    """The moving source's injection (step_kernels.make_inject_kernel's, over the ``count`` entries the
    follow kernel wrote this step, ŵ read in float64), cached."""
    key = (scalar, int(form))
    if key in _INJECT:
        return _INJECT[key]
    s = scalar
    FORM = int(form)

    if form >= 0:
        @wp.kernel(module="unique")
        def inject(idx: wp.array(dtype=wp.int32), wts: wp.array(dtype=wp.float64), count: wp.array(dtype=wp.int32),
                   table: wp.array2d(dtype=wp.float64), src: int, clock: wp.array(dtype=wp.int32),
                   dt64: wp.float64, rho0_i: wp.array(dtype=s), c0_i: wp.array(dtype=s), dt: s, linear: int,
                   volume: wp.array(dtype=s), drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s),
                   pr: wp.array(dtype=s), work: wp.array(dtype=wp.float64)):
            """δρ_i += dt ρ0_i Q(t^n + dt/2) ŵ_i over this step's support; |work| added to ``work``."""
            k = wp.tid()
            if k >= count[0]:
                return
            q = source_strength(table, src, (wp.float64(clock[0]) + wp.float64(0.5)) * dt64)
            inject_one_media(idx[k], s(wts[k]), q, dt64, rho0_i, c0_i, dt, linear, FORM, volume, drho, inv_rho, pr,
                             work)
    else:
        @wp.kernel(module="unique")
        def inject(idx: wp.array(dtype=wp.int32), wts: wp.array(dtype=wp.float64), count: wp.array(dtype=wp.int32),
                   table: wp.array2d(dtype=wp.float64), src: int, clock: wp.array(dtype=wp.int32),
                   dt64: wp.float64, rho0: s, c0: s, dt: s, linear: int, volume: wp.array(dtype=s),
                   drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s),
                   work: wp.array(dtype=wp.float64)):
            """δρ_i += dt ρ0 Q(t^n + dt/2) ŵ_i over this step's support; |work| added to ``work``."""
            k = wp.tid()
            if k >= count[0]:
                return
            q = source_strength(table, src, (wp.float64(clock[0]) + wp.float64(0.5)) * dt64)
            inject_one(idx[k], s(wts[k]), q, dt64, rho0, c0, dt, linear, volume, drho, inv_rho, pr, work)

    _INJECT[key] = inject
    return inject


def check_moving(sources: Sequence, c0: float, host_only: bool = False) -> None:
    """ConfigError naming ``path`` where a moving source's line or circle reaches Mach 1 or more (or more than
    source_paths.MAX_MACH) in sound speed ``c0`` (m/s, the fastest medium's), naming ``sources`` where a
    moving source is asked of several ranks (``host_only``: parallel/ranks.py's set-up); a function path's
    speed is checked when the run's steps are known (:meth:`MovingSources.set_time_step`)."""
    for s in sources:
        if not s.moves:
            continue
        if host_only:
            raise ConfigError("sources", "a moving source runs on one rank (its support crosses the ranks' slabs "
                              "as it moves); run it without ranks")
        if not isinstance(s.path, FunctionPath):
            check_mach(s.path, c0)


def path_times(dt: float, n_steps: int) -> np.ndarray:
    """t^n + dt/2 for n = 0 .. n_steps - 1, s: the times the sources are injected at."""
    return (np.arange(n_steps, dtype=np.float64) + 0.5) * dt


def check_path(k: int, times: np.ndarray, positions: np.ndarray, rs: float, box, walls: Sequence = (),
               layers: Sequence = ()) -> None:
    """ConfigError naming ``path`` where source ``k``'s support (radius ``rs`` m around ``positions``
    (T, d) at ``times`` (T,)) leaves ``box`` on an open axis, reaches a layer or crosses a wall."""
    lo, hi = np.asarray(box.lo, dtype=np.float64), np.asarray(box.hi, dtype=np.float64)
    open_axes = ~np.asarray(box.periodic, dtype=bool)

    def refuse(bad, what):
        first = int(np.argmax(bad))
        x = positions[first]
        raise ConfigError("path", f"moving source {k} {what} at t = {times[first]:.6g} s (at "
                          f"({', '.join(f'{v:.4g}' for v in x)}) m, support radius {rs:.4g} m); shorten t_end, "
                          f"slow the source or move its path")

    out = np.any(((positions - rs < lo) | (positions + rs > hi)) & open_axes[None, :], axis=1)
    if np.any(out):
        refuse(out, "leaves the domain")
    for layer in layers:
        a = layer.axis
        q = (1 if layer.side == "high" else -1) * (positions[:, a] - layer.start)
        if np.any(q > -rs):
            refuse(q > -rs, f"enters the layer from {layer.start} m on axis {a}")
    for w in walls:
        axis, position = getattr(w, "axis", None), getattr(w, "position", None)
        if axis is None or position is None:  # a shaped domain's wall: its inside test
            continue
        bad = (np.abs(positions[:, axis] - position) < rs) | ~w.fluid(positions)
        if np.any(bad):
            refuse(bad, f"reaches the wall at {position} m on axis {axis}")


class MovingSources:
    """The moving sources of a run on the device (module doc).

    Args:
        sources: the moving PointSources.   x: (N, d) float64 m, the real particles; volume (N,) m^d.
        box: the domain (geometry.Box).   kernel: the smoothing kernel (physics/kernels.py).
        hs: the sources' smoothing length h_s, m.   scalar, device: the run's.
        form: -1 (one medium) or the interface form (step_kernels.INTERFACE_FORMS).
        walls, layers: what the path may not reach (:func:`check_path`).
        c0: the fastest sound speed, m/s: a function path's Mach number is checked against it.
    """

    def __init__(self, sources: Sequence, x: np.ndarray, volume: np.ndarray, box, kernel, hs: float, scalar,
                 device, form: int = -1, walls: Sequence = (), layers: Sequence = (), c0: float = None):
        self.sources = list(sources)
        self.c0 = c0
        self.box, self.walls, self.layers = box, tuple(walls), tuple(layers)
        x = np.asarray(x, dtype=np.float64)
        n, self.dim = x.shape
        self.x, self.volume_h = x, np.asarray(volume, dtype=np.float64)
        self.kind, self.hs, self.rs = kernel.kind, float(hs), float(kernel.radius(hs))
        period = np.asarray(box.period(), dtype=np.float64)
        if np.any((period > 0.0) & (period <= 2.0 * self.rs)):
            raise ConfigError("box", f"a moving source needs periodic axes longer than two source supports "
                              f"({2 * self.rs:.4g} m)")
        self.scalar, self.device, self.form = scalar, device, int(form)
        pad = lambda v: np.concatenate([np.asarray(v, dtype=np.float64), np.zeros(3 - self.dim)])  # noqa: E731
        self.lo, self.hi, self.period = (wp.vec3d(*pad(v)) for v in (box.lo, box.hi, period))
        pts = np.zeros((n, 3))
        pts[:, :self.dim] = x
        self.points = wp.array(pts, dtype=wp.vec3d, device=device)
        self.volume = wp.array(self.volume_h, dtype=wp.float64, device=device)
        dims = grid_dims(x.max(axis=0) - x.min(axis=0) + 2.0 * self.rs, self.rs, n)
        self.grid = wp.HashGrid(*dims, device=device, dtype=wp.float64)
        self.grid.build(self.points, wp.float64(self.rs))
        self.table = wp.array(source_table(self.sources), dtype=wp.float64, device=device)
        self.inject_kernel = make_inject_kernel(scalar, self.form)
        self.paths = self.idx = self.wts = self.count = self.where = None

    def kernel_list(self) -> list:
        return [follow, self.inject_kernel]

    def device_arrays(self) -> list:
        arrays = [self.points, self.volume, self.table]
        for group in (self.paths, self.idx, self.wts, self.count, self.where):
            arrays += list(group or [])
        return arrays

    def set_time_step(self, dt: float, n_steps: int) -> None:
        """Tabulate each path at t^n + dt/2 (n < n_steps), check it (:func:`check_path`) and size the
        supports' arrays for the most particles any step's support holds."""
        times = path_times(dt, n_steps)
        ends = np.concatenate([[0.0], times, [n_steps * dt]])
        self.paths, self.idx, self.wts, self.count, self.where = [], [], [], [], []
        from scipy.spatial import cKDTree

        tree = cKDTree(self.x, boxsize=None)
        for k, s in enumerate(self.sources):
            x_all = s.position_at(ends)
            if isinstance(s.path, FunctionPath) and self.c0 is not None:
                check_mach(s.path, self.c0, n_steps * dt)
            check_path(k, ends, x_all, self.rs, self.box, self.walls, self.layers)
            x = x_all[1:-1]
            # the most particles within r_s of any tabulated position (+ their periodic images' share)
            cap = int(np.max(tree.query_ball_point(self._wrapped(x), self.rs, return_length=True)))
            if cap == 0:
                raise ConfigError("path", f"moving source {k}: no particle lies within its support on the path")
            cap = cap * (2 if np.any(self.box.periodic) else 1) + 8
            rows = np.zeros((n_steps, 3))
            rows[:, :self.dim] = x
            dev = self.device
            self.paths.append(wp.array(rows, dtype=wp.vec3d, device=dev))
            self.idx.append(wp.zeros(cap, dtype=wp.int32, device=dev))
            self.wts.append(wp.zeros(cap, dtype=wp.float64, device=dev))
            self.count.append(wp.zeros(1, dtype=wp.int32, device=dev))
            self.where.append(wp.zeros(1, dtype=wp.vec3d, device=dev))

    def _wrapped(self, x):
        period = np.asarray(self.box.period(), dtype=np.float64)
        lo = np.asarray(self.box.lo, dtype=np.float64)
        return np.where(period > 0.0, lo + np.mod(x - lo, np.where(period > 0.0, period, 1.0)), x)

    def inject(self, state, dst: int, dt: float, linear: bool) -> None:
        """After the drift n -> n+1: each source's support and weights at X(t^n + dt/2), then its injection."""
        st, dev, s = state, self.device, self.scalar
        for k in range(len(self.sources)):
            wp.launch(follow, 1, inputs=[self.grid.id, self.points, self.volume, self.paths[k], st.clock, self.kind,
                                         self.dim, wp.float64(1.0 / self.hs), wp.float64(self.rs), self.lo, self.hi,
                                         self.period],
                      outputs=[self.idx[k], self.wts[k], self.count[k], self.where[k]], device=dev)
            wp.launch(self.inject_kernel, self.idx[k].shape[0],
                      inputs=[self.idx[k], self.wts[k], self.count[k], self.table, k, st.clock, wp.float64(dt),
                              *st.media, s(dt), int(linear), st.volume],
                      outputs=[st.drho[dst], st.inv_rho[dst], st.pr, st.work], device=dev)

    def current(self) -> list:
        """Per source, (indices (K,) int32, ŵ (K,) float64 1/m^d, X (d,) m) of the last step's injection."""
        out = []
        for k in range(len(self.sources)):
            if self.count is None:
                out.append((np.zeros(0, np.int32), np.zeros(0), np.asarray(self.sources[k].position)))
                continue
            c = int(self.count[k].numpy()[0])
            out.append((self.idx[k].numpy()[:c].copy(), self.wts[k].numpy()[:c].copy(),
                        self.where[k].numpy()[0][:self.dim].copy()))
        return out
