"""What a run writes besides result.npz: field time series for ParaView, animations, probe figures.

All writers are dimension-general (positions (N, d), d = 1, 2, 3) and take their
data from the running simulation at its checks (the ``on_check`` hook of
:func:`warp_acoustics.scenes.plane_wave.run_scene` and of ``Simulation.run``): a check
costs the copy of the field to the host (``sim.snapshot``) and, for the field
writer, the file it writes; the animation is drawn after the run.

* :class:`FieldWriter` — ``DIR/fields/<scene>_<step>.vtu`` (particles as VTK
  vertices with point data p, u (a 3-vector), drho, driven, zone) through meshio,
  and ``DIR/fields.pvd``, the collection that ParaView opens as a time series.
  A field is written at the first check at least ``every`` steps after the last
  written one, and at the end of the run (checks fall every check_interval steps);
  the check copies it to the host, a background thread writes the file.
* :class:`Animator` — the field at every check; :meth:`Animator.save` writes
  ``DIR/<scene>.gif`` (matplotlib's PillowWriter) and, where imageio-ffmpeg is
  installed, ``DIR/<scene>.mp4``: a line plot against the exact solution in 1D,
  a field map in 2D, the mid-plane slice in 3D.
* :func:`probe_figure` — the probes' p(t) against the exact solution, and its spectrum.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from warp_acoustics.io import files
from warp_acoustics.errors import ConfigError


def _positions3(x) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    out = np.zeros((x.shape[0], 3))
    out[:, :x.shape[1]] = x
    return out


def _vector3(u) -> np.ndarray:
    return _positions3(u)


def write_vtu(path, x, fields: dict) -> None:
    """Particles at ``x`` (N,) or (N, d) as VTK vertices with point data ``fields`` (name -> (N,) or (N, d)).

    Vectors (N, d) are padded to 3 components. Written atomically through meshio.
    """
    import meshio

    pts = _positions3(x)
    n = len(pts)
    data = {}
    for name, a in fields.items():
        a = np.asarray(a)
        if a.ndim == 2:
            a = _vector3(a)
        data[name] = a
    mesh = meshio.Mesh(pts, [("vertex", np.arange(n, dtype=np.int64)[:, None])], point_data=data)
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        meshio.write(str(tmp), mesh, file_format="vtu")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_pvd(path, entries) -> None:
    """The ParaView collection ``path`` of ``entries`` = [(t, file relative to path's folder), ...]."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for t, name in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0", file=str(name))
    ET.indent(root) if hasattr(ET, "indent") else None
    with files.atomic_file(path, "wb") as f:
        ET.ElementTree(root).write(f, xml_declaration=True, encoding="utf-8")


def read_pvd(path) -> list:
    """[(t, file), ...] of a collection written by :func:`write_pvd`."""
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def check_every(every, parameter: str = "fields_every") -> int:
    if isinstance(every, (bool, np.bool_)) or not isinstance(every, (int, np.integer)) or every < 0:
        raise ConfigError(parameter, f"must be an integer >= 0 (steps between field files; 0: none), got {every!r}")
    return int(every)


class FieldWriter:
    """Writes the fields at checks (see the module doc) and, on :meth:`close`, the .pvd.

    At a check the run copies the field to the host; the file is written by one
    background thread while the run goes on (``background=False``: at the check).
    """

    def __init__(self, out_dir, name: str, every: int, driven=None, zone=None, background: bool = True):
        self.every = check_every(every)
        self.out = Path(out_dir)
        self.name = name
        self.entries = []
        self.last = None
        self.driven, self.zone = driven, zone
        self.seconds = 0.0  # spent at the checks (the copy; the file too without background)
        self.close_seconds = 0.0  # spent in close() waiting for the last files
        self._pool = None
        self._pending = []
        if background:
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="fields")

    def on_check(self, sim, done: int, n_steps: int) -> None:
        if self.last is not None and done < n_steps and done - self.last < self.every:
            return
        import time

        t0 = time.perf_counter()
        snap = sim.snapshot(sim.dt)
        zone = self.zone if self.zone is not None else getattr(sim, "zone_of", None)
        if self._pool is not None:
            self._pending.append(self._pool.submit(self.write, snap, done, None, zone))
        else:
            self.write(snap, done, None, zone)
        self.last = done
        self.seconds += time.perf_counter() - t0

    def write(self, snap, step: int, sim=None, zone=None) -> None:
        folder = files.prepare_output_dir(self.out / "fields")
        fields = {"p": snap.p, "u": np.asarray(snap.u).reshape(len(snap.p), -1), "drho": snap.drho}
        if zone is None:
            zone = self.zone if self.zone is not None else getattr(sim, "zone_of", None)
        if zone is not None:
            zone = np.asarray(zone, dtype=np.int32)
            fields["zone"] = zone
            fields["driven"] = (zone >= 0).astype(np.int32)
        else:  # no source zones (the 2D/3D scenes' sources are point sources): nothing is driven
            fields["driven"] = (np.asarray(self.driven, dtype=np.int32) if self.driven is not None
                                else np.zeros(len(snap.p), dtype=np.int32))
        name = f"{self.name}_{step:07d}.vtu"
        write_vtu(folder / name, snap.x, fields)
        self.entries.append((snap.t, f"fields/{name}"))

    def close(self) -> Optional[Path]:
        """Wait for the files being written (their errors raised here), then write the .pvd."""
        import time

        t0 = time.perf_counter()
        if self._pool is not None:
            try:
                for f in self._pending:
                    f.result()
            finally:
                self._pool.shutdown(wait=True)
                self._pool, self._pending = None, []
        self.entries.sort()
        self.close_seconds += time.perf_counter() - t0
        if not self.entries:
            return None
        path = self.out / "fields.pvd"
        write_pvd(path, self.entries)
        return path


class Animator:
    """Keeps the field at every check; :meth:`save` draws the animation after the run."""

    def __init__(self, name: str, exact: Optional[Callable] = None, window=None, p_ref: float = 1.0):
        self.name = name
        self.exact = exact  # (x, t) -> p, Pa
        self.window = window  # (lo, hi) drawn in 1D
        self.p_ref = p_ref
        self.x = None
        self.frames = []
        self.seconds = 0.0

    def on_check(self, sim, done: int, n_steps: int) -> None:
        import time

        t0 = time.perf_counter()
        snap = sim.snapshot(sim.dt)
        if self.x is None:
            x = np.array(snap.x, dtype=np.float64)
            self.x = x[:, 0] if x.ndim == 2 and x.shape[1] == 1 else x  # a 1D field scene: positions (N, 1)
        self.frames.append((snap.t, np.array(snap.p, dtype=np.float64)))
        self.seconds += time.perf_counter() - t0

    def save(self, out_dir, fps: int = 10) -> list:
        """Write ``<name>.gif`` (and ``<name>.mp4`` with imageio-ffmpeg) into ``out_dir``; the paths."""
        if not self.frames:
            return []
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib import animation

        out = files.prepare_output_dir(out_dir)
        fig, update = self._figure(plt)
        anim = animation.FuncAnimation(fig, update, frames=len(self.frames), blit=False)
        written = []
        gif = out / f"{self.name}.gif"
        tmp = out / f".{self.name}.gif.tmp.gif"
        try:
            anim.save(str(tmp), writer=animation.PillowWriter(fps=fps), dpi=80)
            os.replace(tmp, gif)
        finally:
            if tmp.exists():
                tmp.unlink()
        written.append(gif)
        try:
            import imageio_ffmpeg
        except ImportError:
            imageio_ffmpeg = None
        if imageio_ffmpeg is not None:
            matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
            mp4 = out / f"{self.name}.mp4"
            anim.save(str(mp4), writer=animation.FFMpegWriter(fps=fps), dpi=100)
            written.append(mp4)
        plt.close(fig)
        return written

    def _figure(self, plt):
        x = self.x
        amp = max(max(float(np.max(np.abs(p))) for _, p in self.frames), 1e-300)
        if x.ndim == 1:
            lo, hi = self.window if self.window is not None else (x.min(), x.max())
            sel = (x >= lo) & (x <= hi)
            fig, ax = plt.subplots(figsize=(8, 3.2))
            (sph,) = ax.plot(x[sel], self.frames[0][1][sel], ".", ms=2, color="tab:blue", label="SPH")
            (ex,) = ax.plot([], [], "-", lw=1, color="k", label="theory") if self.exact else (None,)
            ax.set_xlim(lo, hi)
            ax.set_ylim(-1.15 * amp, 1.15 * amp)
            ax.set_xlabel("x (m)")
            ax.set_ylabel("p (Pa)")
            ax.legend(loc="upper right")
            title = ax.set_title("")
            fig.tight_layout()

            def update(k):
                t, p = self.frames[k]
                sph.set_ydata(p[sel])
                if ex is not None:
                    ex.set_data(x[sel], self.exact(x[sel], t))
                title.set_text(f"{self.name}: t = {t:.4f} s")
                return sph, title

            return fig, update
        pts = x
        if x.shape[1] == 3:  # the mid-plane slice z ~ middle
            z = x[:, 2]
            mid = 0.5 * (z.min() + z.max())
            zs = np.unique(np.round(z, 9))
            near = zs[np.argmin(np.abs(zs - mid))]
            sel = np.abs(z - near) < 1e-9 + 0.25 * (np.diff(zs).min() if zs.size > 1 else 1.0)
        else:
            sel = np.ones(len(x), dtype=bool)
        fig, ax = plt.subplots(figsize=(5.5, 5))
        sc = ax.scatter(pts[sel, 0], pts[sel, 1], c=self.frames[0][1][sel], s=4, cmap="RdBu_r", vmin=-amp, vmax=amp,
                        marker="s", linewidths=0)
        fig.colorbar(sc, ax=ax, label="p (Pa)")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        title = ax.set_title("")
        fig.tight_layout()

        def update(k):
            t, p = self.frames[k]
            sc.set_array(p[sel])
            title.set_text(f"{self.name}: t = {t:.4f} s" + (" (mid-plane z)" if x.shape[1] == 3 else ""))
            return sc, title

        return fig, update


def probe_errors(samples, p_ref: float) -> dict:
    """Per probe: rms and max |p − p_exact| / p_ref over the samples (``samples.p_exact``: probes.ProbeSamples)."""
    err = (samples.p - samples.p_exact) / p_ref
    return {"method": samples.method, "every": samples.every,
            "positions": samples.positions.tolist(),
            "rms_error_rel": np.sqrt(np.mean(err**2, axis=0)).tolist(),
            "max_error_rel": np.max(np.abs(err), axis=0).tolist()}


def probe_figure(samples, f, title: str = "") -> None:
    """p(t) at each probe (with the exact solution ``samples.p_exact`` where known: probes.ProbeSamples) and the
    amplitude spectrum, as PNG into ``f``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, p = samples.t, samples.p
    pe = samples.p_exact
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 6))
    for k in range(p.shape[1]):
        pos = ", ".join(f"{c:g}" for c in samples.positions[k])
        line, = a.plot(t, p[:, k], lw=1.2, label=f"probe {k + 1} at ({pos}) m")
        if pe is not None:
            a.plot(t, pe[:, k], "--", lw=0.8, color=line.get_color())
        if len(t) > 2:
            dt = t[1] - t[0]
            spec = np.abs(np.fft.rfft(p[:, k])) * 2 / len(t)
            freq = np.fft.rfftfreq(len(t), dt)
            b.plot(freq, spec, lw=1.0, color=line.get_color())
    a.set_xlabel("t (s)")
    a.set_ylabel("p (Pa)")
    a.set_title(f"{title}: probes ({samples.method}); dashed: exact" if pe is not None else f"{title}: probes")
    a.legend(fontsize=7, loc="upper left")
    b.set_xlabel("frequency (Hz)")
    b.set_ylabel("|P(f)| (Pa)")
    b.set_xlim(0, max(1.0, min(b.get_xlim()[1], 10 * _peak(samples))))
    fig.tight_layout()
    fig.savefig(f, format="png", dpi=110)
    plt.close(fig)


def _peak(samples) -> float:
    t, p = samples.t, samples.p
    if len(t) < 3:
        return 1.0
    spec = np.abs(np.fft.rfft(p, axis=0)).sum(axis=1)
    freq = np.fft.rfftfreq(len(t), t[1] - t[0])
    return float(freq[1:][np.argmax(spec[1:])]) if len(freq) > 1 else 1.0
