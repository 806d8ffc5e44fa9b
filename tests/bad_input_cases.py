"""The table of bad inputs: every kind a user can pass, and the parameter its one-line error must name.

Each case is (where, what is passed, the parameter the message must name, a
callable that passes it); each expected parameter name is written here by hand,
not taken from the code under test. ``tests/test_inputs.py`` runs them all;
``python -m benchmarks.bad_inputs --update docs/stability.md`` prints them with
their real messages into the docs. A new kind of bad input is a new row here.
"""

from __future__ import annotations

import contextlib
import io as _io
import os
import tempfile
from dataclasses import replace

import numpy as np

from scenarios import counter_propagating, one_way
from warp_acoustics import ConfigError, Medium, Scene, SolverConfig, SourceZone, cli, left_zone, run_scene
from warp_acoustics.model import presets
from warp_acoustics.solver import reference
from warp_acoustics.model.geometry import Box, ParticleSet, tube
from warp_acoustics.solver.simulation import Simulation

NAN, INF = float("nan"), float("inf")


def _scene(**changes) -> Scene:
    return replace(one_way.scene(t_end=0.01), **changes)


_DEFAULT = object()


def _sim(particles=_DEFAULT, medium=_DEFAULT, config=_DEFAULT, **kw) -> Simulation:
    return Simulation(tube(0.0, 10.0, 0.5) if particles is _DEFAULT else particles,
                        Medium() if medium is _DEFAULT else medium,
                        SolverConfig(dx=0.5) if config is _DEFAULT else config, **kw)


def _particles(x, volume=None) -> ParticleSet:
    """A 1D ParticleSet at ``x`` (m) in the box reaching half a spacing (0.25 m) beyond its ends."""
    x = np.asarray(x, dtype=np.float64)
    box = Box((float(x.min()) - 0.25,), (float(x.max()) + 0.25,), (False,))
    return ParticleSet(x[:, None], np.full(x.shape, 0.5) if volume is None else np.asarray(volume), box, None, 0.5)


def _run(**initial_or_args):
    sim = _sim()
    return sim.run(**initial_or_args)


def _cfg(**kw):
    return SolverConfig(**kw).validate()


def _config_cases():
    yield from [
        ("SolverConfig", "dx=0", "dx", lambda: _cfg(dx=0)),
        ("SolverConfig", "dx=-0.1", "dx", lambda: _cfg(dx=-0.1)),
        ("SolverConfig", "dx=nan", "dx", lambda: _cfg(dx=NAN)),
        ("SolverConfig", "dx=inf", "dx", lambda: _cfg(dx=INF)),
        ("SolverConfig", "dx='0.05' (a string)", "dx", lambda: _cfg(dx="0.05")),
        ("SolverConfig", "h_ratio=0", "h_ratio", lambda: _cfg(h_ratio=0.0)),
        ("SolverConfig", "h_ratio=0.4 (cubic: support 0.8 dx)", "h_ratio", lambda: _cfg(h_ratio=0.4)),
        ("SolverConfig", "h_ratio=0.3, kernel='quintic'", "h_ratio", lambda: _cfg(h_ratio=0.3, kernel="quintic")),
        ("SolverConfig", "kernel='gaussian'", "kernel", lambda: _cfg(kernel="gaussian")),
        ("SolverConfig", "kernel=None", "kernel", lambda: _cfg(kernel=None)),
        ("SolverConfig", "cfl=0", "cfl", lambda: _cfg(cfl=0.0)),
        ("SolverConfig", "cfl=nan", "cfl", lambda: _cfg(cfl=NAN)),
        ("SolverConfig", "cfl=2.5 (above the limit)", "cfl", lambda: _cfg(cfl=2.5)),
        ("SolverConfig", "search='kdtree'", "search", lambda: _cfg(search="kdtree")),
        ("SolverConfig", "structure='octree'", "structure", lambda: _cfg(structure="octree")),
        ("SolverConfig", "update='never'", "update", lambda: _cfg(update="never")),
        ("SolverConfig", "precision='float16'", "precision", lambda: _cfg(precision="float16")),
        ("SolverConfig", "device='cuda:7'", "device", lambda: _cfg(device="cuda:7")),
        ("SolverConfig", "device=0", "device", lambda: _cfg(device=0)),
        ("SolverConfig", "graph='yes'", "graph", lambda: _cfg(graph="yes")),
        ("SolverConfig", "allow_unstable=1", "allow_unstable", lambda: _cfg(allow_unstable=1)),
        ("SolverConfig", "progress=None", "progress", lambda: _cfg(progress=None)),
        ("SolverConfig", "check_interval=-2", "check_interval", lambda: _cfg(check_interval=-2)),
        ("SolverConfig", "check_interval=2.5", "check_interval", lambda: _cfg(check_interval=2.5)),
        ("SolverConfig", "check_interval=True", "check_interval", lambda: _cfg(check_interval=True)),
        ("SolverConfig", "energy_growth_limit=0.5", "energy_growth_limit", lambda: _cfg(energy_growth_limit=0.5)),
        ("SolverConfig", "energy_growth_limit=nan", "energy_growth_limit", lambda: _cfg(energy_growth_limit=NAN)),
        ("Medium", "c0=0", "c0", lambda: Medium(c0=0.0).validate()),
        ("Medium", "c0=-340", "c0", lambda: Medium(c0=-340.0).validate()),
        ("Medium", "c0=inf", "c0", lambda: Medium(c0=INF).validate()),
        ("Medium", "rho0=0", "rho0", lambda: Medium(rho0=0.0).validate()),
        ("Medium", "rho0=nan", "rho0", lambda: Medium(rho0=NAN).validate()),
    ]


def _geometry_cases():
    yield from [
        ("tube", "dx=0", "dx", lambda: tube(0.0, 1.0, 0.0)),
        ("tube", "x_min=nan", "x_min", lambda: tube(NAN, 1.0, 0.1)),
        ("tube", "x_max=inf", "x_max", lambda: tube(0.0, INF, 0.1)),
        ("tube", "x_max=-1 < x_min=0", "x_max", lambda: tube(0.0, -1.0, 0.1)),
        ("tube", "dx=5 on [0, 1] (one particle)", "dx", lambda: tube(0.0, 1.0, 5.0)),
        ("tube", "dx=1e-12 on [0, 80] (8e13 particles)", "dx", lambda: tube(0.0, 80.0, 1e-12)),
        ("tube", "jitter=-0.1", "jitter", lambda: tube(0.0, 1.0, 0.1, jitter=-0.1)),
        ("tube", "jitter=0.5", "jitter", lambda: tube(0.0, 1.0, 0.1, jitter=0.5)),
        ("tube", "seed=-1", "seed", lambda: tube(0.0, 1.0, 0.1, jitter=0.1, seed=-1)),
        ("tube", "seed=1.5", "seed", lambda: tube(0.0, 1.0, 0.1, seed=1.5)),
        ("Simulation", "zones=['left']", "zones", lambda: _sim(zones=["left"])),
        ("Simulation", "overlapping zones", "zones",
         lambda: _sim(tube(-2.0, 1.0, 0.1), config=SolverConfig(dx=0.1),
                      zones=[left_zone(-2.0, 0.0, 1.0, 1.0), left_zone(-1.0, 0.5, 1.0, 1.0)])),
        ("SourceZone", "x_max=-5 < x_min=-1", "zone", lambda: SourceZone(-1.0, -5.0, 1.0, 1.0, 1, 0.0)),
        ("SourceZone", "x_min=nan", "zone x_min", lambda: SourceZone(NAN, 0.0, 1.0, 1.0, 1, 0.0)),
        ("SourceZone", "amplitude=-50", "amplitude", lambda: SourceZone(-1.0, 0.0, -50.0, 1.0, 1, 0.0)),
        ("SourceZone", "omega=0", "omega", lambda: SourceZone(-1.0, 0.0, 50.0, 0.0, 1, 0.0)),
        ("SourceZone", "direction=0", "direction", lambda: SourceZone(-1.0, 0.0, 50.0, 1.0, 0, 0.0)),
        ("SourceZone", "direction=True", "direction", lambda: SourceZone(-1.0, 0.0, 50.0, 1.0, True, 0.0)),
        ("SourceZone", "x_ref=inf", "zone x_ref", lambda: SourceZone(-1.0, 0.0, 50.0, 1.0, 1, INF)),
        ("Scene.validate", "name=''", "name", lambda: _scene(name="").validate()),
        ("Scene.validate", "name='a/b'", "name", lambda: _scene(name="a/b").validate()),
        ("Scene.validate", "medium=None", "medium", lambda: _scene(medium=None).validate()),
        ("Scene.validate", "medium=Medium(c0=nan)", "c0", lambda: _scene(medium=Medium(c0=NAN)).validate()),
        ("Scene.validate", "x_min=nan", "x_min", lambda: _scene(x_min=NAN).validate()),
        ("Scene.validate", "x_max=-20 < x_min", "x_max", lambda: _scene(x_max=-20.0).validate()),
        ("Scene.validate", "physical=(10, 5)", "physical", lambda: _scene(physical=(10.0, 5.0)).validate()),
        ("Scene.validate", "physical=(0, 100) beyond x_max=80", "domain",
         lambda: _scene(physical=(0.0, 100.0)).validate()),
        ("Scene.validate", "physical=5", "physical", lambda: _scene(physical=5.0).validate()),
        ("Scene.validate", "zones='left'", "zones", lambda: _scene(zones="left").validate()),
        ("Scene.validate", "t_end=0", "t_end", lambda: _scene(t_end=0.0).validate()),
        ("Scene.validate", "p_ref=0", "p_ref", lambda: _scene(p_ref=0.0).validate()),
        ("Scene.validate", "regions={'r': (5, 1)}", "regions", lambda: _scene(regions={"r": (5.0, 1.0)}).validate()),
        ("run_scene", "scene=None", "scene", lambda: run_scene(None, SolverConfig())),
        ("run_scene", "config={'dx': 0.1}", "config", lambda: run_scene(one_way.scene(), {"dx": 0.1})),
        ("run_scene", "jitter=0.7", "jitter", lambda: run_scene(one_way.scene(t_end=0.01), SolverConfig(dx=0.5),
                                                                jitter=0.7)),
        ("run_scene", "zone outside [x_min, x_max]", "zones",
         lambda: run_scene(_scene(zones=[left_zone(-30.0, -20.0, 50.0, 50.0)]), SolverConfig(dx=0.5))),
        ("run_scene", "dx=5: source zone narrower than the kernel support", "zones",
         lambda: run_scene(one_way.scene(t_end=0.01), SolverConfig(dx=5.0, allow_under_resolved=True))),
        ("run_scene", "dx=5: 8.5 points per wavelength", "dx",
         lambda: run_scene(one_way.scene(t_end=0.01), SolverConfig(dx=5.0))),
        ("run_scene", "t_end=0.5: the front has left the domain at 0.235 s", "t_end",
         lambda: run_scene(one_way.scene(t_end=0.5), SolverConfig(dx=0.5))),
        ("SolverConfig", "diffusion=1e9 (stable only at a tiny CFL)", "diffusion", lambda: _cfg(diffusion=1e9)),
    ]


def _boundary_sim(walls=(), layers=()):
    from warp_acoustics.model.boundaries import Layer, Wall

    return Simulation(tube(-10.0, 40.0, 0.5), Medium(), SolverConfig(dx=0.5),
                        zones=[left_zone(-10.0, 0.0, 50.0, 50.0)], walls=[Wall(*w) for w in walls],
                        layers=[Layer(*layer) for layer in layers], absorber="damping")


def _simulation_cases():
    yield from [
        ("Simulation", "particles=None", "particles", lambda: _sim(particles=None)),
        ("Simulation", "medium='air'", "medium", lambda: _sim(medium="air")),
        ("Simulation", "config={'dx': 0.5}", "config", lambda: _sim(config={"dx": 0.5})),
        ("Simulation", "positions not ascending, structure band", "structure",
         lambda: _sim(_particles(np.arange(20.0)[::-1] * 0.5), config=SolverConfig(dx=0.5, structure="band"))),
        ("Simulation", "two particles at one position", "x",
         lambda: _sim(_particles([0, 0.5, 0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5]))),
        ("Simulation", "a volume of 0", "volume", lambda: _sim(_particles(np.arange(20) * 0.5, np.zeros(20)))),
        ("Simulation", "3 particles, shorter than the support", "box", lambda: _sim(tube(0.0, 1.0, 0.5))),
        ("Simulation", "a wall inside a source zone", "wall position",
         lambda: _boundary_sim(walls=(("rigid", -5.0, "low"),))),
        ("Simulation", "a wall 3 spacings beyond the particles", "wall position",
         lambda: _boundary_sim(walls=(("rigid", 41.5, "high"),))),
        ("Simulation", "a mirror wall a quarter spacing off the half-spacing", "wall position",
         lambda: _boundary_sim(walls=(("rigid", 40.125, "high"),))),
        ("Simulation", "an absorbing layer over a source zone", "thickness",
         lambda: _boundary_sim(layers=((0.0, 15.0, "low"),))),
        ("Wall", "wall kind 'soft'", "wall kind", lambda: _boundary_sim(walls=(("soft", 40.0, "high"),))),
        ("Layer", "layer thickness 0", "thickness", lambda: _boundary_sim(layers=((40.0, 0.0, "high"),))),
        ("Simulation.run", "t_end=0", "t_end", lambda: _run(t_end=0.0)),
        ("Simulation.run", "t_end=nan", "t_end", lambda: _run(t_end=NAN)),
        ("Simulation.run", "on_check=5", "on_check", lambda: _run(t_end=0.01, on_check=5)),
        ("Simulation.run", "initial=5", "initial", lambda: _run(t_end=0.01, initial=5)),
        ("Simulation.run", "initial drho0 of the wrong length", "initial drho0",
         lambda: _run(t_end=0.01, initial=(np.zeros(3), np.zeros((21, 1))))),
        ("Simulation.run", "initial u0 with a nan", "initial u0",
         lambda: _run(t_end=0.01, initial=(np.zeros(21), np.full((21, 1), NAN)))),
        ("Simulation.run", "initial drho0 = -2 rho0", "initial drho0",
         lambda: _run(t_end=0.01, initial=(np.full(21, -2.0), np.zeros((21, 1))))),
        ("one_way.run", "dx=0", "dx", lambda: one_way.run(dx=0.0)),
        ("one_way.run", "cfll=1.0 (typo)", "cfll", lambda: one_way.run(dx=0.5, cfll=1.0)),
        ("one_way.run", "amplitude=-50", "amplitude", lambda: one_way.run(dx=0.5, amplitude=-50.0)),
        ("one_way.run", "omega=0", "omega", lambda: one_way.run(dx=0.5, omega=0.0)),
        ("one_way.run", "c0=inf", "c0", lambda: one_way.run(dx=0.5, c0=INF)),
        ("one_way.run", "x_min=5", "x_min", lambda: one_way.run(dx=0.5, x_min=5.0)),
        ("one_way.run", "length=-80", "length", lambda: one_way.run(dx=0.5, length=-80.0)),
        ("one_way.run", "t_end=nan", "t_end", lambda: one_way.run(dx=0.5, t_end=NAN)),
        ("one_way.run", "kernel='cubic spline'", "kernel", lambda: one_way.run(dx=0.5, kernel="cubic spline")),
        ("one_way.run", "device='cuda:99'", "device", lambda: one_way.run(dx=0.5, device="cuda:99")),
        ("counter_propagating.run", "amplitude_rigth=0 (typo)", "amplitude_rigth",
         lambda: counter_propagating.run(dx=0.5, amplitude_rigth=0.0)),
        ("counter_propagating.run", "zone_width=0", "zone_width", lambda: counter_propagating.run(dx=0.5, zone_width=0.0)),
        ("presets.solver_config", "preset='best'", "preset", lambda: presets.solver_config("best")),
        ("presets.solver_config", "neighbours='allpairs' (renamed)", "neighbours",
         lambda: presets.solver_config(neighbours="allpairs")),
        ("one_way.run", "neighbours='allpairs' (renamed)", "neighbours", lambda: one_way.run(dx=0.5, neighbours="allpairs")),
        ("reference.Scheme", "correction='cspm'", "correction",
         lambda: reference.Scheme(tube(0.0, 10.0, 0.5).x, 0.5, 1.2, 340.0, "cubic", 1.0, correction="cspm")),
        ("reference.Scheme", "diffusion=-0.1", "diffusion",
         lambda: reference.Scheme(tube(0.0, 10.0, 0.5).x, 0.5, 1.2, 340.0, "cubic", 1.0, diffusion=-0.1)),
        ("Result.save", "out_dir below a regular file", "out",
         lambda: one_way.run(dx=0.5, t_end=0.01).save(_unwritable_dir(), figures=False)),
    ]


def _cli(*argv, module=one_way):
    """Run a scene's command line in-process; return (status, stderr).

    A bad input must leave no result behind: if metrics.json was written anyway,
    a second line saying so is added to stderr (and the one-line check fails).
    """
    argv = list(argv) + ["--quiet", "--no-figures"]
    if "--t-end" not in argv and module is one_way:
        argv += ["--t-end", "0.01"]
    out = None
    if "--out" not in argv:
        out = tempfile.mkdtemp(prefix="bad_inputs_")
        argv += ["--out", out]
    err = _io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(_io.StringIO()):
        try:
            status = cli.main(module.NAME, module.NAME, module.add_arguments, module.build, argv)
        except SystemExit as e:  # argparse
            status = e.code
    text = err.getvalue()
    if out is not None and os.path.exists(os.path.join(out, "metrics.json")):
        text = text.rstrip("\n") + "\n(and it wrote metrics.json)\n"
    return status, text


def _unwritable_dir() -> str:
    path = os.path.join(tempfile.mkdtemp(prefix="bad_out_"), "a_file")
    with open(path, "w") as f:
        f.write("x")
    return os.path.join(path, "sub")  # a directory below a regular file cannot exist


def _finished_dir() -> str:
    """A folder holding a finished run: its metrics.json says status "ok"."""
    path = tempfile.mkdtemp(prefix="finished_")
    with open(os.path.join(path, "metrics.json"), "w") as f:
        f.write('{"status": "ok"}')
    return path


def _cli_cases():
    # our messages spell a parameter as its flag, with the Python name where it differs
    flags = [
        ("--dx 0", "--dx", ["--dx", "0"]),
        ("--dx -1", "--dx", ["--dx", "-1"]),
        ("--dx nan", "--dx", ["--dx", "nan"]),
        ("--dx abc", "--dx", ["--dx", "abc"]),
        ("--dx 1e-12", "--dx", ["--dx", "1e-12"]),
        ("--dx 20", "--dx", ["--dx", "20"]),
        ("--dx 20 --allow-under-resolved", "zones", ["--dx", "20", "--allow-under-resolved"]),
        ("--omega 1e6", "--dx", ["--omega", "1e6"]),
        ("--t-end 100", "--t-end (t_end)", ["--t-end", "100"]),
        ("--h-ratio 0.3", "--h-ratio (h_ratio)", ["--h-ratio", "0.3"]),
        ("--kernel foo", "--kernel", ["--kernel", "foo"]),
        ("--cfl 3", "--cfl", ["--cfl", "3"]),
        ("--cfl 5", "--cfl", ["--cfl", "5"]),
        ("--cfl -1", "--cfl", ["--cfl", "-1"]),
        ("--diffusion 1e9", "--diffusion", ["--diffusion", "1e9"]),
        ("--search octree", "--search", ["--search", "octree"]),
        ("--neighbours hashgrid (renamed)", "--neighbours", ["--neighbours", "hashgrid"]),
        # --structure lattice in 1D runs on the d-dimensional solver; what it cannot do is refused
        ("--structure lattice --search allpairs (1D)", "--search", ["--structure", "lattice", "--search", "allpairs"]),
        ("--dim 4", "--dim", ["--dim", "4"]),
        ("--dim 2 --structure band", "--structure", ["--dim", "2", "--structure", "band"]),
        ("--across 8 (1D)", "--across", ["--across", "8"]),
        ("--update sometimes", "--update", ["--update", "sometimes"]),
        ("--precision half", "--precision", ["--precision", "half"]),
        ("--precision float16", "--precision", ["--precision", "float16"]),
        ("--device cuda:9", "--device", ["--device", "cuda:9"]),
        ("--device foo", "--device", ["--device", "foo"]),
        ("--preset best", "--preset", ["--preset", "best"]),
        ("--amplitude -50", "--amplitude", ["--amplitude", "-50"]),
        ("--omega 0", "--omega", ["--omega", "0"]),
        ("--c0 0", "--c0", ["--c0", "0"]),
        ("--c0 inf", "--c0", ["--c0", "inf"]),
        ("--rho0 0", "--rho0", ["--rho0", "0"]),
        ("--rho0 -1", "--rho0", ["--rho0", "-1"]),
        ("--t-end 0", "--t-end (t_end)", ["--t-end", "0"]),
        ("--length -1", "--length", ["--length", "-1"]),
        ("--x-min 5", "--x-min (x_min)", ["--x-min", "5"]),
        ("--checkpoint-every -1", "--checkpoint-every (checkpoint_every)", ["--checkpoint-every", "-1"]),
        ("--resume <a folder without a checkpoint>", "--resume", ["--resume", tempfile.gettempdir()]),
        ("--out <a path below a regular file>", "--out", None),
        ("--out <a regular file>", "--out", "file"),
        ("--out /proc/... (not writable, even by root)", "--out", ["--out", "/proc/warp_acoustics_out"]),
        ("--out <a finished run's folder> without --overwrite", "--out", "finished"),
        ("--frobnicate", "--frobnicate", ["--frobnicate"]),
    ]
    for label, param, argv in flags:
        if argv is None:
            yield ("command line", label, param, lambda: _cli("--out", _unwritable_dir()))
        elif argv == "file":
            yield ("command line", label, param, lambda: _cli("--out", os.path.dirname(_unwritable_dir())))
        elif argv == "finished":
            yield ("command line", label, param, lambda: _cli("--out", _finished_dir()))
        else:
            yield ("command line", label, param, (lambda a: lambda: _cli(*a))(argv))
    cp_flags = [
        ("--amplitude -1", "--amplitude", ["--amplitude", "-1"]),
        ("--amplitude-right nan", "--amplitude-right (amplitude_right)", ["--amplitude-right", "nan"]),
        ("--amplitude 0 --amplitude-right 0", "--amplitude", ["--amplitude", "0", "--amplitude-right", "0"]),
        ("--length 0", "--length", ["--length", "0"]),
        ("--length inf", "--length", ["--length", "inf"]),
        ("--omega 0", "--omega", ["--omega", "0"]),
        ("--t-end -0.3", "--t-end (t_end)", ["--t-end", "-0.3"]),
        ("--t-end 1 --zones driven (the waves reach the far zones)", "--t-end (t_end)",
         ["--t-end", "1", "--zones", "driven"]),
        ("--zones open", "--zones", ["--zones", "open"]),
        ("--zone-width -10", "--zone-width (zone_width)", ["--zone-width", "-10"]),
        ("--c0 nan", "--c0", ["--c0", "nan"]),
    ]
    for label, param, argv in cp_flags:
        yield ("command line", f"counter_propagating {label}", param,
               (lambda a: lambda: _cli("--dx", "0.25", *a, module=counter_propagating))(argv))
    from scenarios import absorbing_layer, tube_reflection

    boundary_flags = [  # issue 10: walls, layers, validity of t_end
        (one_way, "--t-end 0.3 (the front passes the open end)", "--t-end (t_end)", ["--t-end", "0.3"]),
        (one_way, "--end closed", "--end", ["--end", "closed"]),
        (absorbing_layer, "--thickness 13 (thicker than the 12-wavelength domain)", "--thickness", ["--thickness", "13"]),
        (absorbing_layer, "--ppw 2", "--ppw", ["--ppw", "2"]),
        (tube_reflection, "--end soft", "--end", ["--end", "soft"]),
        (tube_reflection, "--signal noise", "--signal", ["--signal", "noise"]),
        (tube_reflection, "--width 20 (the pulse does not fit)", "--width", ["--width", "20"]),
        (tube_reflection, "--t-end -1", "--t-end (t_end)", ["--t-end", "-1"]),
    ]
    for module, label, param, argv in boundary_flags:
        yield ("command line", f"{module.NAME} {label}", param,
               (lambda m, a: lambda: _cli("--dx", "0.25", *a, module=m))(module, argv))


def _field_cli(module, *argv):
    """Run a d-dimensional scene's command line (cli.main, kind "field") in-process; return (status, stderr)."""
    argv = list(argv) + ["--quiet", "--no-figures"] + ([] if "--out" in argv else
                                                       ["--out", tempfile.mkdtemp(prefix="bad_inputs_")])
    err = _io.StringIO()
    main = getattr(module, "main", None)
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(_io.StringIO()):
        try:
            if main is not None:
                status = main(argv)
            else:
                status = cli.main(module.NAME, module.NAME, module.add_arguments, module.build, argv,
                                  kind="field", method_defaults=getattr(module, "method_defaults", None))
        except SystemExit as e:  # argparse
            status = e.code
    text = err.getvalue()
    if os.path.exists(os.path.join(argv[argv.index("--out") + 1], "metrics.json")):
        text = text.rstrip("\n") + "\n(and it wrote metrics.json)\n"
    return status, text


def _boundary_nd_cases():
    """Issue 10's 2D/3D parts: walls, layers, probes and their scenes."""
    from scenarios import absorbing_layer, room_modes, wall_source

    rows = [
        (room_modes, "--ly 0.05 (a room smaller than the kernel support)", "--ly", ["--ly", "0.05", "--dx", "0.025"]),
        (room_modes, "--dx 0.03 (does not divide the room)", "--dx", ["--dx", "0.03"]),
        (room_modes, "--centre 2,0.5", "--centre", ["--centre", "2,0.5"]),
        (room_modes, "--lz -1", "--lz", ["--lz", "-1"]),
        (room_modes, "--structure band", "--structure", ["--structure", "band"]),
        (room_modes, "--neighbours allpairs (renamed)", "--neighbours", ["--neighbours", "allpairs"]),
        (wall_source, "--distance 13 (above the particle set)", "--distance", ["--distance", "13"]),
        (absorbing_layer, "--dim 2 --angle 85", "--angle", ["--dim", "2", "--angle", "85"]),
        (absorbing_layer, "--dim 2 --thickness 13 (thicker than the domain)", "--thickness",
         ["--dim", "2", "--thickness", "13"]),
        (absorbing_layer, "--dim 2 --absorber foam", "--absorber", ["--dim", "2", "--absorber", "foam"]),
        (absorbing_layer, "--dim 2 --structure lattice --search allpairs", "--search",
         ["--dim", "2", "--structure", "lattice", "--search", "allpairs"]),
        (absorbing_layer, "--angle 30 (in 1D)", "--angle", ["--angle", "30"]),
        (absorbing_layer, "--dim 4", "--dim", ["--dim", "4"]),
        (room_modes, "--out /proc/... (not writable, even by root)", "--out", ["--out", "/proc/warp_acoustics_out"]),
        (absorbing_layer, "--dim 2 --out /proc/...", "--out", ["--dim", "2", "--out", "/proc/warp_acoustics_out"]),
    ]
    for module, label, param, argv in rows:
        yield ("command line", f"{module.NAME} {label}", param,
               (lambda m, a: lambda: _field_cli(m, "--t-end", "0.001", *a) if m is not absorbing_layer
                else _field_cli(m, "--dx", "0.25", *a))(module, argv))
    from warp_acoustics.model.boundaries import Layer, Wall
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.model.point_sources import PointSource
    from warp_acoustics.solver.simulation import Simulation

    def sim(correction="none", **kw):
        ps = box_lattice(Box((0.0, 0.0), (1.0, 1.0), (False, False)), 0.05)
        return Simulation(ps, Medium(), SolverConfig(dx=0.05, h_ratio=1.3, cfl=1.5, correction=correction), **kw)

    api = [
        ("Simulation probe outside the domain", "probes", dict(probes=[(2.0, 0.5)])),
        ("Simulation wall inside a point source's distribution", "wall position",
         dict(walls=[Wall("rigid", 0.5, "high", 0)], sources=[PointSource((0.45, 0.5), 1e-3, "harmonic", 340.0)])),
        ("Simulation wall 1.5 spacings beyond the particles", "wall position",
         dict(walls=[Wall("rigid", 1.075, "high", 0)])),
        ("Simulation walls closer than the kernel support", "walls",
         dict(walls=[Wall("rigid", 0.0, "low", 0), Wall("rigid", 0.1, "high", 0)])),
        ("Simulation layer thicker than the domain", "thickness", dict(layers=[Layer(0.5, 1.5, "high")])),
        ("Simulation absorber 'foam'", "absorber", dict(layers=[Layer(0.5, 0.5, "high")], absorber="foam")),
        ("Simulation SPH probe beyond a wall", "probes",
         dict(walls=[Wall("rigid", 0.9 + 0.025, "high", 0)], probes=[(0.95, 0.5)])),
        ("Simulation probe_method 'linear'", "probe_method", dict(probes=[(0.5, 0.5)], probe_method="linear")),
    ]
    for label, param, kw in api:
        yield ("python", label, param, (lambda k: lambda: sim(**k))(kw))


def _run_limits_cases():
    """Issue 25: a run too large for memory, and a source below the resolution, refused before any step."""
    from scenarios import periodic_pulse
    from warp_acoustics.model.config import Medium as _Medium
    from warp_acoustics.model.domain import FieldScene, build
    from warp_acoustics.model.geometry import Box
    from warp_acoustics.model.point_sources import PointSource
    from warp_acoustics.solver import memory

    yield ("command line", "one_way --dx 1e-7 (9e8 particles: too large for memory)", "--dx",
           lambda: _cli("--dx", "1e-7"))
    yield ("command line", "periodic_pulse --dim 3 --dx 0.01 (2.2e8 particles: too large for memory)", "--dx",
           lambda: _field_cli(periodic_pulse, "--dim", "3", "--dx", "0.01", "--t-end", "0.001"))
    yield ("python", "memory.check_scene: 1e10 particles in 3D", "dx",
           lambda: memory.check_scene(10**10, 3, SolverConfig(dx=1e-3), None))
    yield ("python", "memory.check of a 1 GiB run with 0.5 GiB free", "dx",
           lambda: memory.check(memory.estimate(2_000_000, 3, SolverConfig(dx=0.01), "lattice"), host_free=2**29))

    box2 = Box((0.0, 0.0), (4.0, 3.0), (True, True))

    def scene(src, dx=0.04, **kw):
        return build(FieldScene("room", box2, _Medium(343.0, 1.2), 0.01, 1.0, exact=lambda x, t, s: (x[:, 0], None),
                                sources=[src], **kw), SolverConfig(dx=dx, h_ratio=1.3, cfl=1.5))

    yield ("python", "2D scene: a 2 kHz Ricker at dx = 0.04 m (2.6 points per wavelength at 1.64 f0)", "dx",
           lambda: scene(PointSource((1.3, 1.1), 1e-3, "ricker", 2000.0, 6e-4)))
    yield ("python", "2D scene: a 1 kHz Gaussian at dx = 0.04 m", "dx",
           lambda: scene(PointSource((1.3, 1.1), 1e-3, "gaussian", 1000.0, 6e-4)))
    yield ("python", "2D scene: a 500 Hz tone at dx = 0.04 m (17 points per wavelength)", "dx",
           lambda: scene(PointSource((1.3, 1.1), 1e-3, "harmonic", 500.0)))
    yield ("python", "2D scene: a 300 Hz tone in a slower second medium (c0 = 200 m/s) at dx = 0.04 m", "dx",
           lambda: scene(PointSource((1.3, 1.1), 1e-3, "harmonic", 300.0),
                         regions=[(_Medium(200.0, 1.2), lambda x: x[:, 0] > 3.0)]))
    cube = Box((0.0,) * 3, (1.0,) * 3, (True,) * 3)
    yield ("python", "3D Simulation: a 1 kHz Ricker at dx = 0.05 m", "dx",
           lambda: build(FieldScene("cube", cube, _Medium(), 0.01, 1.0, exact=lambda x, t, s: (x[:, 0], None),
                                    sources=[PointSource((0.5,) * 3, 1e-3, "ricker", 1000.0, 2e-3)]),
                         SolverConfig(dx=0.05, h_ratio=1.3, cfl=1.5)))
    from warp_acoustics.scenes import field_scene as _fs  # noqa: F401 (the scene file's front end)
    toml = os.path.join(tempfile.mkdtemp(prefix="bad_inputs_"), "room_2k.toml")
    with open(os.path.join(os.path.dirname(__file__), "..", "examples", "room_2d.toml")) as f:
        text = f.read().replace("frequency = 250.0", "frequency = 2000.0").replace("delay = 0.0048", "delay = 0.0006")
    with open(toml, "w") as f:
        f.write(text)
    yield ("command line", "scene file: room_2d.toml with a 2 kHz Ricker at dx = 0.04 m", "--dx",
           lambda: _scene_file_cli(toml))


def _geometry_file_cases():
    """Scene files with a bad [geometry] polygon (io/scene_file.py): refused naming the file and the key."""
    folder = tempfile.mkdtemp(prefix="bad_inputs_")
    head = '[scene]\nname = "g"\ndimension = 2\nt_end = 0.01\n[[pulses]]\ncenter = [0.2, 0.02]\nsigma = 0.1\n' \
           'amplitude = 1.0\n[geometry]\nwall = "rigid"\n'
    for what, polygon, extra in (("a self-intersecting polygon (a bow-tie)", "[[0, 0], [1, 1], [1, 0], [0, 1]]", ""),
                                 ("a polygon of two vertices", "[[0, 0], [1, 1]]", ""),
                                 ("a room 0.05 m wide at dx = 0.02 m (kernel support 0.052 m)",
                                  "[[0, 0], [2, 0], [2, 0.05], [0, 0.05]]", "[method]\ndx = 0.02\n")):
        path = os.path.join(folder, f"geometry_{len(os.listdir(folder))}.toml")
        with open(path, "w") as f:
            f.write(head + f"polygon = {polygon}\n" + extra)
        yield ("command line", f"scene file: {what}", f"{path}: geometry.polygon", lambda p=path: _scene_file_cli(p))


def _rir_cases():
    """``run FILE.toml --rir`` (scenes/room_response.py, analysis/rir.py, io/audio.py): refused before the run."""
    folder = tempfile.mkdtemp(prefix="bad_inputs_")
    with open(os.path.join(os.path.dirname(__file__), "..", "examples", "room_2d.toml")) as f:
        room = f.read()
    gaussian = room.replace('waveform = "ricker"', 'waveform = "gaussian"')
    no_probes = "\n".join(line for line in room.splitlines() if not line.startswith(("[[probes]]", "x = [")))
    tone = room.replace('waveform = "ricker"', 'waveform = "harmonic"')
    for what, text, flags, param in (
            ("--rir-fs 200 below twice the band's upper edge", gaussian, ["--rir-fs", "200"], "--rir-fs (rir_fs)"),
            ("--rir-fs 16000.5, not a whole rate", gaussian, ["--rir-fs", "16000.5"], "--rir-fs (rir_fs)"),
            ("--rir in a scene without probes", no_probes, [], "--probes"),
            ("--rir with a tone for its source", tone, [], "sources")):
        path = os.path.join(folder, f"rir_{len(os.listdir(folder))}.toml")
        with open(path, "w") as f:
            f.write(text)
        yield ("command line", f"scene file: room_2d.toml, {what}", param,
               lambda p=path, fl=flags: _scene_file_cli(p, ["--rir", *fl]))
    from warp_acoustics.io import audio

    yield ("python", "a WAV at 0 Hz (io/audio.write_wav)", "rir_fs",
           lambda: audio.write_wav(os.path.join(folder, "a.wav"), np.zeros(4), 0))


def _scene_file_cli(path, flags=()):
    """Run ``warp-acoustics run PATH`` in-process; return (status, stderr)."""
    from warp_acoustics import command

    err = _io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(_io.StringIO()):
        try:
            status = command.main(["run", path, "--quiet", "--no-figures", *flags, "--out",
                                   tempfile.mkdtemp(prefix="bad_inputs_")])
        except SystemExit as e:
            status = e.code
    return status, err.getvalue()


def cases():
    """All cases as (where, what, parameter, callable)."""
    return (list(_config_cases()) + list(_geometry_cases()) + list(_simulation_cases()) + list(_cli_cases())
            + list(_boundary_nd_cases()) + list(_run_limits_cases()) + list(_geometry_file_cases())
            + list(_rir_cases()))


def outcome(case) -> tuple:
    """(kind, message): ('ConfigError', msg), ('exit N', stderr) or ('accepted', '') / ('other', repr)."""
    where, what, param, call = case
    if where == "command line":
        status, err = call()
        return f"exit {status}", err.strip()
    try:
        call()
    except ConfigError as e:
        return "ConfigError", str(e)
    except Exception as e:  # noqa: BLE001 - reported, and the test fails on it
        return "other", f"{type(e).__name__}: {e}"
    return "accepted", ""
