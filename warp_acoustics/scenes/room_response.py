"""``warp-acoustics run FILE.toml --rir``: the room impulse responses of a 2D/3D scene file's run.

With ``--rir`` the file's one point source must be a fixed pulse (gaussian or ricker: its spectrum is known in
closed form, analysis/rir.py) and the scene must have probes (the file's [[probes]] or ``--probes``); the band
(analysis/rir.rir_band: where the source's spectrum is at least 1e-2 of its peak, up to the frequency the run
resolves at 20 points per wavelength) and the rate ``--rir-fs`` (a WAV's whole rate, at least twice the
band's upper edge) are checked before the run, and bad input is refused in one line. After the run, from
the files it wrote (probes.npz, result.npz for the source's distribution over the particles), it writes into
the output folder ``rir.npz``, ``rir_<k>.wav`` and ``rir_<k>.png`` per receiver k = 1.. (analysis/rir.write_rir)
and adds to metrics.json ``t30_s``, ``t20_s``, ``edt_s`` (per receiver, null with its reason in
``decay_reasons``) and ``rir`` (the band, the rates).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from warp_acoustics import cli
from warp_acoustics.analysis import rir
from warp_acoustics.errors import ConfigError
from warp_acoustics.io import files
from warp_acoustics.physics.kernels import get_kernel


def add_flags(parser) -> None:
    """--rir and --rir-fs."""
    g = parser.add_argument_group("room impulse responses")
    g.add_argument("--rir", action="store_true",
                   help="deconvolve the probes' record into impulse responses in the resolved band: rir.npz, "
                        "rir_<k>.wav, rir_<k>.png, and t30_s, t20_s, edt_s per probe in metrics.json (one gaussian or "
                        "ricker point source)")
    g.add_argument("--rir-fs", type=float, default=rir.DEFAULT_FS, metavar="HZ",
                   help="sample rate of rir.npz and the WAV files, Hz, at least twice the band's upper edge "
                        "(default %(default)s)")


def checked(args, config, scene, held: dict):
    """``scene``, once ``--rir``'s input is checked (module doc); what the run's end needs kept in ``held``."""
    if not getattr(args, "rir", False):
        return scene
    if len(scene.sources) != 1:
        raise ConfigError("sources", f"--rir deconvolves one point source's signal; the scene has {len(scene.sources)}")
    source = rir.check_source(scene.sources[0])
    if args.probes is None and len(scene.probes) == 0:
        raise ConfigError("probes", "--rir needs receivers: give the file [[probes]] or pass --probes")
    band = rir.rir_band(source, scene.medium.c0, config.dx)
    fs = rir.check_rate(args.rir_fs, band)
    held.update(args=args, config=config, scene=scene, band=band, fs=fs)
    return scene


def finish(held: dict, name: str) -> int:
    """After a run with ``--rir``: the responses computed from its files and written (module doc); the exit status."""
    args = held.get("args")
    if args is None:
        return cli.EXIT_OK
    scene, config = held["scene"], held["config"]
    out = Path(args.out or f"results/{name}")
    say = (lambda *a: None) if args.quiet else print
    try:
        with np.load(out / "probes.npz", allow_pickle=False) as z:
            t, p = z["t"], z["p"]
        with np.load(out / "result.npz", allow_pickle=False) as z:
            positions = z["positions"]
        source = scene.sources[0]
        spread = rir.spread_of(source, positions, scene.box, config.dx, get_kernel(config.kernel))
        rr = rir.impulse_responses(t, p, source, scene.medium.rho0, held["band"], held["fs"], spread,
                                   scene.medium.c0, scene.box.dim)
        written = rir.write_rir(out, rr, figures=not args.no_figures, name=name)
        metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
        metrics.update(rir.rir_metrics(rr))
        files.write_json(out / "metrics.json", metrics)
    except ConfigError as e:
        print(f"error: {e.parameter}: {e.message}", file=sys.stderr)
        return cli.EXIT_BAD_INPUT
    lo, hi = rr["band_hz"]
    say(f"  room impulse responses: band {lo:.4g} to {hi:.4g} Hz (band_hz), fs = {rr['fs']} Hz, "
        f"{rr['h'].shape[0]} receiver(s)")
    for k, d in enumerate(rr["decay"], 1):
        vals = ", ".join(f"{key[:-2].upper()} " + ("n/a" if d[key] is None else f"{d[key]:.3g} s")
                         for key in ("t30_s", "t20_s", "edt_s"))
        say(f"  receiver {k}: {vals}")
    say("  wrote " + ", ".join(str(w) for w in written))
    return cli.EXIT_OK
