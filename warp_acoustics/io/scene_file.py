"""Scene files: a scene described in TOML, read into a 1D :class:`warp_acoustics.scenes.plane_wave.Scene` or a 2D/3D
:class:`warp_acoustics.scenes.field_scene.FieldScene` (``dimension = 2`` or ``3``: :func:`parse_nd` lists its tables).

``warp-acoustics run FILE.toml --out DIR`` runs one (see docs/howto.md for the
format). The file is data: it is parsed with ``tomllib`` (``tomli`` before Python
3.11) and every value is checked against the schema below; nothing in it is
evaluated. A bad file is refused with a :class:`ConfigError` whose parameter is
``FILE: table.key`` and whose message ends with the line of that key where it can
be found (TOML syntax errors: the parser's own line and column).

Tables (keys in brackets are optional, with their defaults):

* ``[scene]`` name, t_end (s), [p_ref (Pa): the sum of the zones' amplitudes],
  [dimension = 1], [t_valid (s): latest time the exact solution holds], [t_valid_reason],
  [description];
* ``[medium]`` [c0 = 340 m/s], [rho0 = 1 kg/m^3];
* ``[domain]`` x_min, x_max (m: all particles, zones included), [physical = [x_min, x_max]]
  where errors are measured;
* ``[[zones]]`` side (``"left"``: a wave towards +x entering at x_max; ``"right"``:
  towards −x entering at x_min), x_min, x_max, amplitude (Pa), omega (rad/s), [x_ref];
* ``[boundaries]`` [transparent = false | true | {order, strength}], [[walls]] kind,
  position, side (or, instead of kind, ``wall = { impedance = Z }``: an impedance wall, Z in units of
  rho0 c0; or ``wall = { reflection = R }``, ``wall = { absorption = ALPHA }`` at normal incidence); [[layers]] start, thickness, side, [order], [strength];
* ``[regions]`` name = [lo, hi]: errors also reported over these sub-domains;
* ``[[details]]`` title, window = [lo, hi]: detail panels of the figure;
* ``[[probes]]`` x (m); ``[output]`` [probe_every = 1], [probe_method = "sph"],
  [fields_every = 0], [animate = false]: the command-line flags' defaults;
* ``[method]`` [preset] and any of dx, h_ratio, kernel, cfl, structure, search, update,
  precision, device, correction, formulation, diffusion, diffusion_form, order (2 or 4): the
  defaults of the method flags (flags given on the command line win); what the
  file leaves out is the scene's method: SolverConfig's in 1D, the 2D/3D scenes'
  (field_scene.METHOD_DEFAULTS) in 2D and 3D.

A 2D file may give a shaped room instead of a box: ``[geometry]`` polygon = [[x, y], ...] (m, at least three
vertices, either orientation, the ring not crossing itself), [holes = [[[x, y], ...], ...]] (obstacles inside it),
wall = "rigid" | "release" (the whole surface). It replaces ``[domain]`` and ``[boundaries]``; its pulses and
probes must lie inside the polygon. The room is filled and closed at the run's spacing and kernel
(scenes/modal.py: interpolated ghosts mirrored across the local surface), so :attr:`SceneFile.build` makes its
scene from the run's config; a room narrower than a kernel support there is refused naming ``geometry.polygon``.
``warp-acoustics run FILE --modes N`` measures its N lowest spectral lines (scenes/modal.py).
A 3D file gives its shaped room as ``[geometry]`` mesh = "FILE" (a closed triangle surface, STL, OBJ or PLY, m;
the path relative to the scene file) and wall = "rigid" | "release" (model/meshes.py); an open mesh, an
unreadable file or a room thinner than a kernel support is refused in one line naming ``geometry.mesh`` and the
mesh file.
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional

import numpy as np

from warp_acoustics.model.boundaries import Boundaries, Layer, Profile, Wall, impedance_wall, zone_profile
from warp_acoustics.errors import ConfigError
from warp_acoustics import validation
from warp_acoustics.model import meshes, shapes
from warp_acoustics.scenes import modal
from warp_acoustics.scenes.field_scene import free_field_scene
from warp_acoustics.model.geometry import Box
from warp_acoustics.model.point_sources import WAVEFORMS, PointSource
from warp_acoustics.model.source_paths import path_from_data
from warp_acoustics.model.probes import METHODS, ProbeSpec
from warp_acoustics.scenes.plane_wave import Scene
from warp_acoustics.model.config import RENAMED, Medium
from warp_acoustics.physics.high_order import ORDERS
from warp_acoustics.model.sources import left_zone, right_zone

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

METHOD_KEYS = ("preset", "dx", "h_ratio", "kernel", "cfl", "structure", "search", "update", "precision", "device",
               "correction", "formulation", "diffusion", "diffusion_form", "order")
NUMERIC_METHOD_KEYS = ("dx", "h_ratio", "cfl", "diffusion")
OUTPUT_KEYS = {"probe_every": int, "probe_method": str, "fields_every": int, "animate": bool}
TABLES = ("scene", "medium", "domain", "zones", "boundaries", "regions", "details", "probes", "output", "method")
TABLES_ND = ("scene", "medium", "domain", "geometry", "sources", "pulses", "boundaries", "probes", "output",
             "method")
ND_OUTPUT_KEYS = {"probe_every": int, "probe_method": str, "fields_every": int, "animate": bool}


@dataclass
class SceneFile:
    """A parsed scene file: the scene, the method and output defaults, and where it came from."""

    path: Path
    scene: object
    method: dict = field(default_factory=dict)
    output: dict = field(default_factory=dict)
    description: str = ""
    #: a file with [geometry]: ``build(config, n_modes=None, t_end=None) -> FieldScene`` (the room filled at
    #: config's spacing; t_end s: None, the file's);
    #: ``scene`` is then None, ``name`` and ``dim`` say what it is
    build: Optional[object] = None
    name: str = ""
    dim: int = 0


class _Reader:
    def __init__(self, path: Path, text: str):
        self.path, self.lines = path, text.splitlines()

    def line_of(self, table: str, index: Optional[int], key: Optional[str]) -> Optional[int]:
        """1-based line of ``key`` in ``[table]`` (the ``index``-th ``[[table]]``), or of the header."""
        current, count, header = None, {}, None
        for n, raw in enumerate(self.lines, 1):
            line = raw.split("#", 1)[0].strip()
            m = re.match(r"^\[\[\s*([A-Za-z0-9_.]+)\s*\]\]$", line) or re.match(r"^\[\s*([A-Za-z0-9_.]+)\s*\]$", line)
            if m:
                current = m.group(1)
                count[current] = count.get(current, -1) + 1
                if current == table and (index is None or count[current] == index) and header is None:
                    header = n
                continue
            if current == table and (index is None or count.get(current) == index) and key is not None:
                if re.match(rf"^{re.escape(key)}\s*=", line):
                    return n
            if current is None and key is not None and table == "" and re.match(rf"^{re.escape(key)}\s*=", line):
                return n
        return header

    def fail(self, table: str, index: Optional[int], key: Optional[str], message: str):
        where = table + (f"[{index}]" if index is not None else "") + (f".{key}" if key else "")
        line = self.line_of(table, index, key)
        raise ConfigError(f"{self.path}: {where}", message + (f" (line {line})" if line else ""))


def load(path) -> SceneFile:
    """Read and check ``path``; ConfigError naming the file and key on any problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise ConfigError("scene file", f"cannot read {str(path)!r}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise ConfigError("scene file", f"{path} is not UTF-8 text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}", f"not valid TOML: {e}") from None
    return parse(data, _Reader(path, text))


def _table(r, data, name, required=True):
    value = data.get(name)
    if value is None:
        if required:
            r.fail(name, None, None, f"the file needs a [{name}] table")
        return {}
    if not isinstance(value, dict):
        r.fail(name, None, None, f"must be a table [{name}], got {type(value).__name__}")
    return value


def _keys(r, table, index, value: dict, allowed):
    for key in value:
        if key not in allowed:
            r.fail(table, index, key, f"unknown key; allowed in [{table}]: {', '.join(allowed)}")


def _num(r, table, index, value: dict, key, default=None, positive=False, non_negative=False):
    if key not in value:
        if default is None:
            r.fail(table, index, key, "is required (a number)")
        return float(default)
    v = value[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
        r.fail(table, index, key, f"must be a finite number, got {v!r}")
    if positive and not v > 0:
        r.fail(table, index, key, f"must be > 0, got {v!r}")
    if non_negative and not v >= 0:
        r.fail(table, index, key, f"must be >= 0, got {v!r}")
    return float(v)


def _str(r, table, index, value: dict, key, default=None, choices=None):
    if key not in value:
        if default is None:
            r.fail(table, index, key, "is required (a string)")
        return default
    v = value[key]
    if not isinstance(v, str):
        r.fail(table, index, key, f"must be a string, got {v!r}")
    if choices is not None and v not in choices:
        r.fail(table, index, key, f"must be one of {', '.join(choices)}, got {v!r}")
    return v


def _interval(r, table, index, key, v):
    if (not isinstance(v, list) or len(v) != 2 or any(isinstance(a, bool) or not isinstance(a, (int, float))
                                                      for a in v) or not v[1] > v[0]):
        r.fail(table, index, key, f"must be [lo, hi] with lo < hi (m), got {v!r}")
    return float(v[0]), float(v[1])


def _array(r, data, name):
    value = data.get(name, [])
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        r.fail(name, None, None, f"must be an array of tables [[{name}]]")
    return value


def _build(r, table, index, fn, *args, **kwargs):
    """Call a constructor; its ConfigError re-raised naming the file, the table and the key."""
    try:
        return fn(*args, **kwargs)
    except ConfigError as e:
        key = e.parameter.split()[-1]
        r.fail(table, index, key, e.message)


def _output(r, data, keys: dict) -> dict:
    """The [output] table, each of ``keys`` (name -> int, bool or str) checked."""
    o = _table(r, data, "output", required=False)
    _keys(r, "output", None, o, tuple(keys))
    output = {}
    for key, kind in keys.items():
        if key in o:
            v = o[key]
            if kind is int and (isinstance(v, bool) or not isinstance(v, int) or v < 0):
                r.fail("output", None, key, f"must be an integer >= 0 (steps), got {v!r}")
            if kind is bool and not isinstance(v, bool):
                r.fail("output", None, key, f"must be true or false, got {v!r}")
            if kind is str:
                _str(r, "output", None, o, key, choices=METHODS)
            output[key] = v
    if output.get("probe_every", 1) < 1:
        r.fail("output", None, "probe_every", "must be an integer >= 1 (steps between probe samples)")
    return output


def _method(r, data) -> dict:
    """The [method] table: each key checked (a renamed one: what replaced it)."""
    meth = _table(r, data, "method", required=False)
    for key in meth:
        if key in RENAMED:
            r.fail("method", None, key, RENAMED[key])
    _keys(r, "method", None, meth, METHOD_KEYS)
    order = meth.get("order", 2)
    if isinstance(order, bool) or order not in ORDERS:
        r.fail("method", None, "order", f"must be one of {', '.join(map(str, ORDERS))}, got {order!r}")
    return {key: int(meth[key]) if key == "order" else _num(r, "method", None, meth, key)
            if key in NUMERIC_METHOD_KEYS else _str(r, "method", None, meth, key) for key in meth}


def parse(data: dict, r: _Reader) -> SceneFile:
    s = _table(r, data, "scene")
    dim = s.get("dimension", 1)
    if isinstance(dim, bool) or dim not in (1, 2, 3):
        r.fail("scene", None, "dimension", f"must be 1, 2 or 3, got {dim!r}")
    if dim > 1:
        return parse_nd(data, r, dim)
    for key in data:
        if key not in TABLES:
            r.fail("", None, key, f"unknown table or key; allowed: {', '.join(TABLES)}")
    _keys(r, "scene", None, s, ("name", "t_end", "p_ref", "dimension", "t_valid", "t_valid_reason", "description"))
    name = _scene_name(r, s)
    t_end = _num(r, "scene", None, s, "t_end", positive=True)
    medium = _medium(r, data)
    d = _table(r, data, "domain")
    _keys(r, "domain", None, d, ("x_min", "x_max", "physical"))
    x_min, x_max = _num(r, "domain", None, d, "x_min"), _num(r, "domain", None, d, "x_max")
    if not x_max > x_min:
        r.fail("domain", None, "x_max", f"must exceed x_min = {x_min:g} m, got {x_max:g}")
    physical = _interval(r, "domain", None, "physical", d["physical"]) if "physical" in d else (x_min, x_max)
    if not (x_min <= physical[0] and physical[1] <= x_max):
        r.fail("domain", None, "physical", f"{list(physical)} must lie inside [x_min, x_max] = [{x_min:g}, {x_max:g}]")
    zones = []
    for i, z in enumerate(_array(r, data, "zones")):
        _keys(r, "zones", i, z, ("side", "x_min", "x_max", "amplitude", "omega", "x_ref"))
        side = _str(r, "zones", i, z, "side", choices=("left", "right"))
        lo, hi = _num(r, "zones", i, z, "x_min"), _num(r, "zones", i, z, "x_max")
        amp = _num(r, "zones", i, z, "amplitude", non_negative=True)
        omega = _num(r, "zones", i, z, "omega", positive=True)
        zone = _build(r, "zones", i, left_zone if side == "left" else right_zone, lo, hi, amp, omega)
        if "x_ref" in z:
            from dataclasses import replace

            zone = _build(r, "zones", i, replace, zone, x_ref=_num(r, "zones", i, z, "x_ref"))
        zones.append(zone)
    if "p_ref" in s:
        p_ref = _num(r, "scene", None, s, "p_ref", positive=True)
    else:
        p_ref = sum(z.amplitude for z in zones)
        if not p_ref > 0:
            r.fail("scene", None, "p_ref", "is required when no zone has an amplitude > 0 (Pa, errors are "
                   "relative to it)")
    b = _table(r, data, "boundaries", required=False)
    _keys(r, "boundaries", None, b, ("transparent", "walls", "layers"))
    boundaries = None
    if b:
        tr = b.get("transparent", False)
        if isinstance(tr, bool):
            transparent = zone_profile() if tr else None
        elif isinstance(tr, dict):
            _keys(r, "boundaries.transparent", None, tr, ("order", "strength"))
            base = zone_profile()
            transparent = _build(r, "boundaries.transparent", None, Profile,
                                 _num(r, "boundaries.transparent", None, tr, "order", base.order, non_negative=True),
                                 _num(r, "boundaries.transparent", None, tr, "strength", base.strength, positive=True))
        else:
            r.fail("boundaries", None, "transparent", f"must be true, false or a table {{order, strength}}, got {tr!r}")
        walls, layers = [], []
        for i, w in enumerate(_array(r, b, "walls") if "walls" in b else []):
            _keys(r, "boundaries.walls", i, w, ("kind", "position", "side", "wall"))
            walls.append(_plane_wall(r, i, w, None))
        for i, ly in enumerate(_array(r, b, "layers") if "layers" in b else []):
            t = "boundaries.layers"
            _keys(r, t, i, ly, ("start", "thickness", "side", "order", "strength"))
            prof = _build(r, t, i, Profile, _num(r, t, i, ly, "order", Profile.order, non_negative=True),
                          _num(r, t, i, ly, "strength", Profile.strength, positive=True))
            layers.append(_build(r, t, i, Layer, _num(r, t, i, ly, "start"),
                                 _num(r, t, i, ly, "thickness", positive=True), _str(r, t, i, ly, "side"), prof))
        boundaries = _build(r, "boundaries", None, Boundaries, walls=tuple(walls), layers=tuple(layers),
                            transparent=transparent)
    regions = {}
    for key, v in _table(r, data, "regions", required=False).items():
        regions[key] = _interval(r, "regions", None, key, v)
    details = []
    for i, dt in enumerate(_array(r, data, "details")):
        _keys(r, "details", i, dt, ("title", "window"))
        details.append((_str(r, "details", i, dt, "title"), _interval(r, "details", i, "window", dt.get("window"))))
    output = _output(r, data, OUTPUT_KEYS)
    probes = None
    rows = []
    for i, pr in enumerate(_array(r, data, "probes")):
        _keys(r, "probes", i, pr, ("x",))
        rows.append([_num(r, "probes", i, pr, "x")])
    if rows:
        probes = ProbeSpec(np.array(rows), output.get("probe_every", 1), output.get("probe_method", "sph"))
    method = _method(r, data)
    t_valid = _num(r, "scene", None, s, "t_valid", positive=True) if "t_valid" in s else None
    params = {"file": str(r.path)}
    scene = Scene(name=name, medium=medium, x_min=x_min, x_max=x_max, physical=physical, zones=zones, t_end=t_end,
                  p_ref=p_ref, regions=regions, params=params, details=details, boundaries=boundaries,
                  t_valid=t_valid, t_valid_reason=_str(r, "scene", None, s, "t_valid_reason",
                                                        "the file's t_valid"), probes=probes)
    try:
        scene.validate()
    except ConfigError as e:
        table = {"x_min": "domain", "x_max": "domain", "physical": "domain", "domain": "domain", "c0": "medium",
                 "rho0": "medium"}.get(e.parameter, "scene")
        r.fail(table, None, e.parameter if table != "scene" or e.parameter in s else None, e.message)
    return SceneFile(r.path, scene, method, output, _str(r, "scene", None, s, "description", ""))


def _vector(r, table, index, value: dict, key, dim, default=None, kind=float):
    if key not in value:
        if default is None:
            r.fail(table, index, key, f"is required ({dim} numbers)")
        return tuple(default)
    v = value[key]
    ok = isinstance(v, list) and len(v) == dim
    if kind is bool:
        ok = ok and all(isinstance(a, bool) for a in v)
    else:
        ok = ok and all(not isinstance(a, bool) and isinstance(a, (int, float)) and np.isfinite(a) for a in v)
    if not ok:
        what = "true/false values" if kind is bool else "finite numbers"
        r.fail(table, index, key, f"must be a list of {dim} {what}, got {v!r}")
    return tuple(kind(a) for a in v)


def _axis(r, table, index, value: dict, dim):
    if "axis" not in value:
        r.fail(table, index, "axis", f"is required: 0 .. {dim - 1} or one of {', '.join('xyz'[:dim])}")
    a = value["axis"]
    if isinstance(a, str) and a in "xyz"[:dim] and len(a) == 1:
        return "xyz".index(a)
    if isinstance(a, bool) or not isinstance(a, int) or not 0 <= a < dim:
        r.fail(table, index, "axis", f"must be 0 .. {dim - 1} or one of {', '.join('xyz'[:dim])}, got {a!r}")
    return a


WALL_TABLE_KEYS = ("impedance", "reflection", "absorption")


def _plane_wall(r, i, w: dict, dim) -> Wall:
    """One [[boundaries.walls]] entry: kind, position, side (and axis in 2D/3D, ``dim`` not None), or instead of
    kind a table ``wall = { impedance = Z }`` (Z in units of rho0 c0; or ``reflection = R``, ``absorption = ALPHA``
    at normal incidence: model/boundaries.wall_impedance), an impedance wall."""
    t = "boundaries.walls"
    position, side = _num(r, t, i, w, "position"), _str(r, t, i, w, "side")
    axis = 0 if dim is None else _axis(r, t, i, w, dim)
    if "wall" not in w:
        return _build(r, t, i, Wall, _str(r, t, i, w, "kind"), position, side, axis)
    spec = w["wall"]
    if not isinstance(spec, dict):
        r.fail(t, i, "wall", f"must be a table {{ impedance = Z }} (or reflection = R, absorption = ALPHA), got "
               f"{spec!r}")
    _keys(r, t + ".wall", i, spec, WALL_TABLE_KEYS)
    kind = w.get("kind", "impedance")
    if kind != "impedance":
        r.fail(t, i, "kind", f"a wall with a wall = {{ ... }} table is an impedance wall: leave kind out or set "
               f"kind = \"impedance\", got {kind!r}")
    try:
        return impedance_wall(position, side, axis, **{k: spec[k] for k in spec})
    except ConfigError as e:
        r.fail(t, i, "wall", f"{e.parameter} {e.message}")


def _scene_name(r, s) -> str:
    """[scene] name: it names the output files."""
    name = _str(r, "scene", None, s, "name")
    if not re.match(r"^[A-Za-z0-9_.-]+$", name):
        r.fail("scene", None, "name", f"must be letters, digits, '_', '-', '.' (it names files), got {name!r}")
    return name


def _medium(r, data) -> Medium:
    """The optional [medium] table: c0 (m/s, default 340) and rho0 (kg/m^3, default 1.0)."""
    m = _table(r, data, "medium", required=False)
    _keys(r, "medium", None, m, ("c0", "rho0"))
    return Medium(_num(r, "medium", None, m, "c0", 340.0, positive=True),
                  _num(r, "medium", None, m, "rho0", 1.0, positive=True))


def parse_nd(data: dict, r: _Reader, dim: int) -> SceneFile:
    """A 2D/3D scene file: box, medium, point sources, initial Gaussian pulses, walls, layers, probes.

    Tables: ``[scene]`` name, dimension, t_end, [p_ref = 1 Pa], [description]; ``[medium]`` [c0], [rho0];
    ``[domain]`` lo, hi (d numbers, m), [periodic = d booleans, default all false]; ``[[sources]]``
    position, amplitude (m^d/s), [waveform = "ricker"], [frequency = 100 Hz], [delay = 0 s], [phase],
    [ramp], [path] (point_sources.PointSource; a moving source's path = {kind = "line", velocity = [...]} or
    {kind = "circle", centre, radius, angular_speed, [start_angle]}: model/source_paths.py); ``[[pulses]]`` center, sigma (m), amplitude (Pa): an initial
    pressure at rest; ``[boundaries]`` [[walls]] kind (or ``wall = { impedance = Z }``, as in 1D), position,
    side, axis; [[layers]] start,
    thickness, side, axis, [order], [strength]; ``[[probes]]`` x (d numbers); ``[output]``
    [probe_every], [probe_method = "nearest" in a box, "sph" in a shaped room: the probes' rule, model/probes.py],
    [fields_every], [animate]; ``[method]`` as in 1D. The exact solution is the
    free field of the sources (summed over their injected distributions and the periodic images)
    when the scene has sources, no pulses, no walls and no layers; otherwise the scene has none and
    its errors are not measured.
    """
    for key in data:
        if key not in TABLES_ND:
            r.fail("", None, key, f"unknown table or key in a {dim}D scene file; allowed: {', '.join(TABLES_ND)}")
    s = _table(r, data, "scene")
    _keys(r, "scene", None, s, ("name", "t_end", "p_ref", "dimension", "description"))
    name = _scene_name(r, s)
    t_end = _num(r, "scene", None, s, "t_end", positive=True)
    p_ref = _num(r, "scene", None, s, "p_ref", 1.0, positive=True)
    medium = _medium(r, data)
    geometry = _geometry(r, data, dim) if "geometry" in data else None
    if geometry is None:
        d = _table(r, data, "domain")
        _keys(r, "domain", None, d, ("lo", "hi", "periodic"))
        lo, hi = _vector(r, "domain", None, d, "lo", dim), _vector(r, "domain", None, d, "hi", dim)
        periodic = _vector(r, "domain", None, d, "periodic", dim, (False,) * dim, kind=bool)
        box = _build(r, "domain", None, Box, lo, hi, periodic)
    else:
        for table in ("domain", "boundaries"):
            if table in data:
                r.fail(table, None, None, f"a file with [geometry] takes its domain and its wall from it; leave "
                       f"[{table}] out")
    sources = []
    for i, src in enumerate(_array(r, data, "sources")):
        t = "sources"
        _keys(r, t, i, src, ("position", "amplitude", "waveform", "frequency", "delay", "phase", "ramp", "path"))
        path = _build(r, t, i, path_from_data, src["path"]) if "path" in src else None
        sources.append(_build(r, t, i, PointSource, _vector(r, t, i, src, "position", dim),
                              _num(r, t, i, src, "amplitude"), _str(r, t, i, src, "waveform", "ricker", WAVEFORMS),
                              _num(r, t, i, src, "frequency", 100.0, positive=True),
                              _num(r, t, i, src, "delay", 0.0, non_negative=True), _num(r, t, i, src, "phase", 0.0),
                              _num(r, t, i, src, "ramp", 2.0, non_negative=True), path))
    pulses = []
    for i, pu in enumerate(_array(r, data, "pulses")):
        _keys(r, "pulses", i, pu, ("center", "sigma", "amplitude"))
        pulses.append((np.array(_vector(r, "pulses", i, pu, "center", dim)),
                       _num(r, "pulses", i, pu, "sigma", positive=True), _num(r, "pulses", i, pu, "amplitude")))
    b = _table(r, data, "boundaries", required=False)
    _keys(r, "boundaries", None, b, ("walls", "layers"))
    walls, layers = [], []
    for i, w in enumerate(_array(r, b, "walls") if "walls" in b else []):
        _keys(r, "boundaries.walls", i, w, ("kind", "position", "side", "axis", "wall"))
        walls.append(_plane_wall(r, i, w, dim))
    for i, ly in enumerate(_array(r, b, "layers") if "layers" in b else []):
        t = "boundaries.layers"
        _keys(r, t, i, ly, ("start", "thickness", "side", "axis", "order", "strength"))
        prof = _build(r, t, i, Profile, _num(r, t, i, ly, "order", Profile.order, non_negative=True),
                      _num(r, t, i, ly, "strength", Profile.strength, positive=True))
        layers.append(_build(r, t, i, Layer, _num(r, t, i, ly, "start"), _num(r, t, i, ly, "thickness", positive=True),
                             _str(r, t, i, ly, "side"), prof, _axis(r, t, i, ly, dim)))
    output = _output(r, data, ND_OUTPUT_KEYS)
    probes = []
    for i, pr in enumerate(_array(r, data, "probes")):
        _keys(r, "probes", i, pr, ("x",))
        probes.append(_vector(r, "probes", i, pr, "x", dim))
    method = _method(r, data)
    description = _str(r, "scene", None, s, "description", "")
    if geometry is not None:
        domain, wall = geometry
        geometry_key = "polygon" if dim == 2 else "mesh"
        for table, key, points in (("pulses", "center", [c for c, _, _ in pulses]), ("probes", "x", probes),
                                   ("sources", "position", [src.position for src in sources])):
            for i, x in enumerate(points):
                if not domain.contains(np.asarray(x, dtype=np.float64)[None, :])[0]:
                    r.fail(table, i, key, f"{list(x)} lies outside the [geometry] {geometry_key}")

        file_t_end = t_end
        if output.get("probe_method", "sph") != "sph":
            r.fail("output", None, "probe_method", "a shaped room's probes are its particles' SPH average (sph); "
                   f"got {output['probe_method']!r}")

        def build(config, n_modes=None, t_end=None):
            end = file_t_end if t_end is None else validation.positive("t_end", t_end)
            try:
                return modal.shaped_room_scene(name, domain, wall, medium, end, config, pulses, sources,
                                               np.array(probes, dtype=np.float64).reshape(-1, dim),
                                               output.get("probe_every", 1), n_modes, p_ref,
                                               params={"file": str(r.path)})
            except ConfigError as e:
                if e.parameter != "dx":
                    raise
                r.fail("geometry", None, geometry_key, f"at dx = {config.dx:g} m: {e.message}")

        return SceneFile(r.path, None, method, output, description, build=build, name=name, dim=dim)
    scene = free_field_scene(name, box, medium, t_end, p_ref, sources, pulses, walls, layers,
                             np.array(probes, dtype=np.float64).reshape(-1, dim), output.get("probe_every", 1),
                             params={"file": str(r.path)})
    if "probe_method" in output:
        scene = replace(scene, probe_method=output["probe_method"])
    return SceneFile(r.path, scene, method, output, description, name=name, dim=dim)


def _points(r, table, key, value, what) -> list:
    """A list of [x, y] points (m) of ``value``, checked (no booleans, finite numbers)."""
    ok = isinstance(value, list) and all(
        isinstance(v, list) and len(v) == 2 and all(not isinstance(a, bool) and isinstance(a, (int, float))
                                                    and np.isfinite(a) for a in v) for v in value)
    if not ok:
        r.fail(table, None, key, f"must be {what}: a list of [x, y] points of finite numbers (m), got {value!r}")
    if len(value) < 3:
        r.fail(table, None, key, f"must be {what} of at least three [x, y] points, got {len(value)}")
    return [[float(a) for a in v] for v in value]


def _surface_wall(r, g) -> str:
    """[geometry] wall: "rigid" or "release" (an impedance table is refused: impedance walls are plane walls)."""
    if isinstance(g.get("wall"), dict):
        r.fail("geometry", None, "wall", "an impedance wall (wall = { ... }) is a plane wall for now: give the room "
               "as [domain] with [[boundaries.walls]]; a [geometry] surface takes \"rigid\" or \"release\"")
    return _str(r, "geometry", None, g, "wall", choices=("rigid", "release"))


def _geometry(r, data, dim):
    """The [geometry] table: (a shapes domain, wall kind): a polygon (2D) or a mesh file (3D, its path relative to the
    scene file); bad geometry refused naming its key (a bad mesh file: naming the file too)."""
    g = _table(r, data, "geometry")
    _keys(r, "geometry", None, g, ("polygon", "holes", "mesh", "wall"))
    if "mesh" in g:
        if dim != 3:
            r.fail("geometry", None, "mesh", f"a [geometry] mesh (a closed triangle surface) needs dimension = 3, "
                   f"got {dim}")
        for key in ("polygon", "holes"):
            if key in g:
                r.fail("geometry", None, key, "a [geometry] mesh is the whole room: leave polygon and holes out")
        if not isinstance(g["mesh"], str) or not g["mesh"]:
            r.fail("geometry", None, "mesh", f"must be the path of an STL, OBJ or PLY file, got {g['mesh']!r}")
        path = Path(g["mesh"])
        if not path.is_absolute():
            path = Path(r.path).parent / path
        wall = _surface_wall(r, g)
        try:
            domain = meshes.mesh(path)
        except ConfigError as e:
            r.fail("geometry", None, "mesh", f"{e.parameter}: {e.message}")
        return domain, wall
    if dim != 2:
        r.fail("scene", None, "dimension", f"a [geometry] polygon needs dimension = 2, got {dim} (3D: mesh = \"FILE\")")
    if "polygon" not in g:
        r.fail("geometry", None, "polygon", "is required: the room's outline as [[x, y], ...] (m)")
    exterior = _points(r, "geometry", "polygon", g["polygon"], "the room's outline")
    holes = g.get("holes", [])
    if not isinstance(holes, list):
        r.fail("geometry", None, "holes", f"must be a list of polygons [[[x, y], ...], ...], got {holes!r}")
    holes = [_points(r, "geometry", "holes", h, f"hole {i}") for i, h in enumerate(holes)]
    wall = _surface_wall(r, g)
    return _build(r, "geometry", None, shapes.polygon, exterior, holes), wall
