"""One-way propagation of a sound wave into a pipe (the paper's Fig. 2).

A wave p = pA sin(omega t - k x) is prescribed on the particles of the source
zone x < 0 at every time level; the particles 0 <= x <= 80 m start at rest. The
exact solution at t is the same wave for 0 <= x <= c0 t and silence beyond.
Defaults are the paper's: pA = 50 Pa, omega = 50 rad/s, c0 = 340 m/s,
rho0 = 1 kg/m^3, domain -10 m to 80 m, compared at t = 0.2 s.

The far end (``end``): ``"open"`` (default) — the particles just stop at the
length, which reflects the wave, so t_end may not exceed length / c0 (unless
``allow_long_run`` / ``--allow-long-run`` forces it);
``"absorbing"`` — an absorbing layer (model/boundaries.py, default thickness in
wavelengths) beyond the length lets the wave leave: any t_end.

``dim`` 2 / 3 (``--dim``): the same scene in a duct / a pipe, periodic across over
``across`` spacings, on the d-dimensional solver (the zone a slab across it, solver/zone_kernels.py),
with the 2D/3D method (scene.METHOD_BY_DIM) where the run does not say; its errors
are against the same exact wave at each particle's x, over every row. In 1D
``--structure lattice|csr`` runs the same scene on the d-dimensional solver at d = 1.

    python -m scenarios.one_way --out results/one_way
    python -m scenarios.one_way --dim 2 --out results/one_way_2d
    result = one_way.run(dx=0.05)       # from Python: arrays and metrics back
"""

from __future__ import annotations

import math
import sys

from warp_acoustics import Medium, Scene, cli, left_zone, run_scene
from warp_acoustics.model.boundaries import DEFAULT_THICKNESS_WAVELENGTHS, Boundaries, Layer
from warp_acoustics.scenes.plane_wave import check_dim, run_config, scene_defaults, split_run_keywords

NAME = "one_way"
ENDS = ("open", "absorbing")


def scene(amplitude=50.0, omega=50.0, c0=340.0, rho0=1.0, t_end=0.2, x_min=-10.0, length=80.0,
          end="open", dim=1, across=None) -> Scene:
    """The scene; lengths in m, amplitude in Pa, omega in rad/s, c0 in m/s, rho0 in kg/m^3, t_end in s;
    ``dim`` 1 (tube), 2 (duct) or 3 (pipe), ``across`` spacings across (2D/3D; None: scene.default_across)."""
    from warp_acoustics import ConfigError, validation

    check_dim(dim, across)
    for name, value in (("amplitude", amplitude), ("omega", omega), ("c0", c0), ("rho0", rho0),
                        ("t_end", t_end), ("length", length)):
        validation.positive(name, value)
    if validation.finite("x_min", x_min) >= 0.0:
        raise ConfigError("x_min", f"must be < 0 (the source zone lies at x < 0), got {x_min}")
    validation.choice("end", end, ENDS)
    # t_end past length / c0 with an open end: refused by run_scene (Scene.t_valid) unless allow_long_run
    k = omega / c0
    front = c0 * t_end
    # detail windows as in Fig. 2: the crest nearest the front, and the front itself
    crest = max(omega * t_end - math.pi / 2, 0.0) / k
    half = 0.08 * 2 * math.pi / k
    layer = DEFAULT_THICKNESS_WAVELENGTHS * 2 * math.pi / k
    details = [("detail of a peak", (crest - half, crest + half)),
               ("start of the sound (wave front)", (front - half, front + half))]
    if front > length:  # the front has left through the absorbing end: a crest near the end, and the end
        n = math.ceil((omega * t_end - math.pi / 2 - k * length) / (2 * math.pi))  # the last crest before the end
        crest = (omega * t_end - math.pi / 2 - 2 * math.pi * n) / k
        details = [("detail of a peak", (crest - half, crest + half)),
                   ("the end of the domain (the wave leaves)", (length - 2 * half, length))]
    return Scene(
        name=NAME,
        medium=Medium(c0, rho0),
        x_min=x_min,
        x_max=length + (layer if end == "absorbing" else 0.0),
        physical=(0.0, length),
        zones=[left_zone(x_min, 0.0, amplitude, omega)],
        t_end=t_end,
        p_ref=amplitude,
        params=dict(amplitude=amplitude, omega=omega, c0=c0, rho0=rho0, t_end=t_end, x_min=x_min, length=length,
                    end=end, **({} if dim == 1 else dict(dim=dim, across=across))),
        details=details,
        boundaries=Boundaries(layers=(Layer(length, layer, "high"),)) if end == "absorbing" else None,
        # an open end reflects the front: the incoming wave is exact until it gets there
        t_valid=length / c0 if end == "open" else None,
        t_valid_reason="when the front reaches the open far end of the particles (length / c0), which reflects "
                       "it (end absorbing runs to any t_end)",
        dim=dim,
        across=across,
    )


DEFAULTS = scene_defaults(scene)  # the scene's parameters and their defaults, as scene() declares them


def run(dx: float = None, preset: str = None, **kwargs):
    """Run the scene from Python and return a :class:`warp_acoustics.Result`.

    Keyword arguments go to :func:`scene` if they name a scene parameter and to
    :class:`warp_acoustics.SolverConfig` otherwise, on top of ``preset`` (see
    warp_acoustics.model.presets; dx None: the preset's, else SolverConfig's), e.g.
    ``run(dx=0.05, h_ratio=1.3, omega=100.0)``; ``dim=2`` or ``3`` runs the duct / pipe with
    scene.METHOD_BY_DIM under the preset.
    """
    scene_kw, method_kw = split_run_keywords(NAME, DEFAULTS, kwargs)
    sc = scene(**scene_kw)
    return run_scene(sc, run_config(sc, preset, dx=dx, **method_kw))


def add_arguments(parser):
    g = parser.add_argument_group("scene (defaults: the paper's)")
    g.add_argument("--amplitude", type=float, default=DEFAULTS["amplitude"], help="pA, Pa (default %(default)s)")
    g.add_argument("--omega", type=float, default=DEFAULTS["omega"], help="rad/s (default %(default)s)")
    g.add_argument("--c0", type=float, default=DEFAULTS["c0"], help="sound speed, m/s (default %(default)s)")
    g.add_argument("--rho0", type=float, default=DEFAULTS["rho0"], help="density, kg/m^3 (default %(default)s)")
    g.add_argument("--t-end", type=float, default=DEFAULTS["t_end"],
                   help="end time, s; with --end open at most length/c0 unless --allow-long-run (default %(default)s)")
    g.add_argument("--end", default=DEFAULTS["end"],
                   help="the far end: open (the particles stop; reflects) or absorbing (a layer; any t-end) "
                        "(default %(default)s)")
    g.add_argument("--length", type=float, default=DEFAULTS["length"], help="end of the domain, m (default %(default)s)")
    g.add_argument("--x-min", type=float, default=DEFAULTS["x_min"],
                   help="start of the source zone, m (default %(default)s)")
    cli.add_dim_flags(g, DEFAULTS["dim"])


def build(args, config) -> Scene:
    from warp_acoustics import validation

    validation.positive("amplitude", args.amplitude)
    validation.positive("omega", args.omega)
    validation.positive("c0", args.c0)
    validation.positive("rho0", args.rho0)
    validation.positive("t_end", args.t_end)
    validation.positive("length", args.length)
    if not (math.isfinite(args.x_min) and args.x_min < 0):
        from warp_acoustics import ConfigError

        raise ConfigError("x_min", f"must be a finite number < 0 (the source zone lies at x < 0), got {args.x_min}")
    validation.choice("end", args.end, ENDS)
    return scene(args.amplitude, args.omega, args.c0, args.rho0, args.t_end, args.x_min, args.length, args.end,
                 args.dim, args.across)


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, method_defaults=cli.dim_method_defaults,
                    method_table=cli.DIM_METHOD_TABLE, **kw)


if __name__ == "__main__":
    sys.exit(main())
