"""A shoebox room three ways: the SPH run, pyroomacoustics' image sources, and the image sum of physics/images.py.

The room [0, L_x] x [0, L_y] x [0, L_z] is closed by six plane walls (model/boundaries.Wall: mirror ghosts);
one fixed pulse source (analysis/rir.py: gaussian or ricker) and receivers at lattice points (the solver's
nearest-particle probes then record exactly there). Three receiver signals, each through the same filters:

* ``sph``: the probes' record of the run (scenes/field_scene.run_field_scene);
* ``peer``: pyroomacoustics' image-source response (``ShoeBox``, ``max_order`` enough for the window, its
  fractional-delay RIR at ``peer_fs``, no air absorption, its high-pass filter off) convolved with the
  source's signal s(t) = rho0 Q'(t): p(t) = c_peer Σ_k h[k] s(t - k / fs - t_filter), t_filter the
  fractional-delay filter's delay (frac_delay_length // 2 samples) and c_peer the factor between its
  amplitude per image and 1 / (4 pi r): :func:`peer_amplitude` measures it on one image (pyroomacoustics 0.11
  builds 1 / r; earlier versions 1 / (4 pi r));
* ``images``: the image sum of the project's free-space Green's function (physics/images.image_pressure).

The solver spreads the source over the particles within its support (analysis/rir.py, D(f)): the two
references are passed through D(f) (a spherically symmetric spread's exact factor), and all three through the
band's mask B(f) of analysis/rir.band_mask where asked (``filter_band``), by FFT on a zero-padded record that
runs a margin past the window (the filters' response to the record's end stays outside it). The measure is the
normalised rms difference over the window [0, t_window]: rms(p - p_ref) / rms(p_ref).

The wall description ``walls`` is {(axis, side): kind or R}: "rigid" (R = +1), "release" (R = -1); an
absorbing wall's coefficients enter the image sum the same way (pyroomacoustics takes an energy absorption
coefficient alpha, R = sqrt(1 - alpha), angle-independent).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Mapping, Optional, Sequence

import numpy as np

from warp_acoustics.analysis import rir
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box
from warp_acoustics.model.probes import weights as probe_weights
from warp_acoustics.physics import images
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.scenes.field_scene import free_field_scene, run_field_scene

KIND_R = {"rigid": 1.0, "release": -1.0}
SIDES = ("low", "high")


def wall_table(walls, dim: int = 3) -> dict:
    """{(axis, side): R} of ``walls`` (a kind for all six, or a mapping of some to a kind or R; the rest rigid)."""
    if isinstance(walls, str):
        walls = {(a, s): walls for a in range(dim) for s in SIDES}
    out = {}
    for a in range(dim):
        for s in SIDES:
            w = (walls or {}).get((a, s), "rigid")
            if isinstance(w, str):
                if w not in KIND_R:
                    raise ConfigError("walls", f"must be one of {', '.join(KIND_R)} or a reflection coefficient, got {w!r}")
                w = KIND_R[w]
            out[(a, s)] = float(w)
    return out


def solver_walls(table: Mapping, lengths) -> list:
    """The model/boundaries.Wall list of a wall table whose coefficients are +1 or -1."""
    out = []
    for (a, s), r in table.items():
        if r not in (1.0, -1.0):
            raise ConfigError("walls", f"the solver's mirror walls are rigid (+1) or release (-1); got R = {r:g}")
        out.append(Wall("rigid" if r > 0 else "release", 0.0 if s == "low" else float(lengths[a]), s, a))
    return out


def on_lattice(x, dx: float) -> np.ndarray:
    """``x`` (..., d) m moved to the nearest lattice point (multiples of dx, as geometry.box_lattice places them)."""
    return np.round(np.asarray(x, dtype=np.float64) / dx) * dx


def peer_amplitude() -> float:
    """pyroomacoustics' amplitude of one image at 1 m: the sum of its RIR's taps for the direct sound of a source
    1 m from a microphone in a large room (order 0, high-pass filter off); 1 / (4 pi) where it builds
    1 / (4 pi r), 1 where it builds 1 / r."""
    import pyroomacoustics as pra

    pra.constants.set("rir_hpf_enable", False)
    room = pra.ShoeBox([8.0, 8.0, 8.0], fs=16000, materials=pra.Material(0.0), max_order=0, air_absorption=False)
    room.add_source([3.0, 4.0, 4.0])
    room.add_microphone([4.0, 4.0, 4.0])
    room.compute_rir()
    return float(np.sum(np.asarray(room.rir[0][0], dtype=np.float64)))


def peer_response(lengths, source, receivers, t, rho0: float, c0: float, fs: int = 96000,
                  absorption: float = 0.0) -> tuple:
    """(p (T, M) Pa, info): pyroomacoustics' image-source response at ``receivers`` convolved with s = rho0 Q'.

    ``absorption``: the walls' energy absorption coefficient (0: rigid). info: max_order, fs, the filter's
    delay (s), the amplitude convention (:func:`peer_amplitude`), pyroomacoustics' version.
    """
    import pyroomacoustics as pra

    t = np.asarray(t, dtype=np.float64)
    lengths = [float(a) for a in lengths]
    pra.constants.set("rir_hpf_enable", False)
    r_max = c0 * (float(t.max()) + 6.0 / (math.pi * source.frequency))
    order = int(math.ceil(r_max / min(lengths))) + 1
    room = pra.ShoeBox(lengths, fs=int(fs), materials=pra.Material(float(absorption)), max_order=order,
                       air_absorption=False)
    room.set_sound_speed(c0)
    room.add_source(list(source.position))
    room.add_microphone(np.asarray(receivers, dtype=np.float64).T)
    room.compute_rir()
    delay = (pra.constants.get("frac_delay_length") // 2) / fs
    amp = peer_amplitude()
    scale = 1.0 / (4.0 * math.pi * amp)  # to 1 / (4 pi r) per image
    out = np.zeros((t.size, len(room.rir)))
    for m, row in enumerate(room.rir):
        h = np.asarray(row[0], dtype=np.float64) * scale
        tk = np.arange(h.size) / fs - delay
        for i0 in range(0, t.size, 64):  # p(t) = Σ_k h[k] s(t - t_k)
            ti = t[i0:i0 + 64]
            out[i0:i0 + 64, m] = rir.source_signal(source, ti[:, None] - tk[None, :], rho0) @ h
    return out, dict(max_order=order, fs=fs, filter_delay_s=delay, amplitude_per_image_times_r=amp,
                     version=pra.__version__)


def filtered(p, dt: float, gain) -> np.ndarray:
    """``p`` (T, M) sampled every dt s through the frequency response ``gain(f)`` (F,) (zero-padded FFT)."""
    p = np.asarray(p, dtype=np.float64)
    n = p.shape[0]
    nfft = rir.fft_length(n)
    f = np.fft.rfftfreq(nfft, dt)
    return np.fft.irfft(np.fft.rfft(p, nfft, axis=0) * np.asarray(gain(f))[:, None], nfft, axis=0)[:n]


def nrms(p, ref) -> np.ndarray:
    """rms(p - ref) / rms(ref) per column (M,)."""
    p, ref = np.asarray(p), np.asarray(ref)
    return np.sqrt(np.mean((p - ref) ** 2, axis=0) / np.mean(ref**2, axis=0))


def compare(lengths: Sequence[float], source, receivers, config: SolverConfig, t_window: float,
            walls="rigid", medium: Medium = Medium(340.0, 1.2), peer: bool = True, peer_fs: int = 96000,
            f_max: Optional[float] = None, filter_band: bool = False, probe_method: str = "nearest",
            run=None) -> dict:
    """Run the shoebox and compare (module doc). Returns a dict: t (T,) s, p_sph, p_peer (None without ``peer``
    or with walls it cannot express), p_images (T, M) Pa after the filters, band_hz, nrms_* (M,), the run's
    metrics, info. ``f_max``: the band's upper edge, Hz, where lower than analysis/rir.rir_band's (the
    scheme's error grows with the wavelengths travelled: a finer dx at the same band converges). ``probe_method``:
    the probes' rule (model/probes.py): "nearest" (the particle's own value) or "sph" (their Shepard average over
    the kernel's support, whose spread factor then filters the references too, as D does the source's; the
    receivers must lie a kernel support from the walls).

    ``source``: a fixed gaussian or ricker point source inside the room; ``receivers`` (M, 3) m; both are used
    where given (put them on lattice points: :func:`on_lattice`). ``walls``: see the module doc. ``run``: the
    solver run, (scene, config) -> Result (default scenes/field_scene.run_field_scene).
    """
    rir.check_source(source)
    lengths = [float(a) for a in lengths]
    dim = len(lengths)
    table = wall_table(walls, dim)
    receivers = np.atleast_2d(np.asarray(receivers, dtype=np.float64))
    box = Box((0.0,) * dim, tuple(lengths), (False,) * dim)
    margin = max(0.25 * t_window, 4.0 / source.frequency)  # run past the window: the filters' edge stays outside
    scene = free_field_scene("shoebox", box, medium, t_window + margin, 1.0, [source], walls=solver_walls(table, lengths),
                             probes=receivers, probe_interval=1)
    scene = replace(scene, probe_method=probe_method)
    result = (run or run_field_scene)(scene, config)
    rec = result.probes
    t, p_sph, where = np.asarray(rec.t), np.asarray(rec.p), np.asarray(rec.positions)
    dt = float(t[1] - t[0])
    band = rir.rir_band(source, medium.c0, config.dx)
    band = (band[0], band[1] if f_max is None else min(band[1], float(f_max)))
    idx, w = result.source_weights[0]
    radii = np.linalg.norm(result.positions[idx] - np.asarray(source.position), axis=1)
    spread = lambda f: rir.spread_factor(f, radii, w, medium.c0, dim)  # noqa: E731
    if probe_method == "sph":  # the probes' Shepard average, as a receiver's spread factor (the same for each)
        kern = get_kernel(config.kernel)
        index, weight = probe_weights(result.positions, np.full(result.positions.shape[0], config.dx ** dim), where,
                                      kern, config.h_ratio * config.dx)
        r_p = np.linalg.norm(result.positions[index[0]] - where[0], axis=1)
        source_only = spread
        spread = lambda f: source_only(f) * rir.spread_factor(f, r_p, weight[0], medium.c0, dim)  # noqa: E731
    mask = (lambda f: rir.band_mask(f, band)) if filter_band else (lambda f: np.ones_like(f))  # noqa: E731
    both = lambda f: spread(f) * mask(f)  # noqa: E731
    p_img = images.image_pressure(where, t, source, lengths, medium.rho0, medium.c0, table)
    win = t <= t_window * (1.0 + 1e-12)
    out = dict(t=t[win], band_hz=list(band), positions=where, metrics=result.metrics, t_window=t_window,
               p_sph=filtered(p_sph, dt, mask)[win], p_images=filtered(p_img, dt, both)[win], p_peer=None, info={})
    out["nrms_sph_images"] = nrms(out["p_sph"], out["p_images"])
    rigid_or_absorbing = all(r >= 0 for r in table.values()) and len(set(table.values())) == 1
    if peer and rigid_or_absorbing:
        r = next(iter(table.values()))
        p_peer, info = peer_response(lengths, source, where, t, medium.rho0, medium.c0, peer_fs,
                                     absorption=1.0 - r * r)
        out["p_peer"], out["info"] = filtered(p_peer, dt, both)[win], info
        out["nrms_sph_peer"] = nrms(out["p_sph"], out["p_peer"])
        out["nrms_peer_images"] = nrms(out["p_peer"], out["p_images"])
    return out
