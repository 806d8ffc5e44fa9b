"""Ghost rules at a re-entrant corner, measured on the L-shaped rooms (docs/shaped_domains.md, the L-room).

A ghost in the cut wedge of a re-entrant polygon vertex v (beyond both faces' lines: (x_g - v) · n_1 > 0 and
(x_g - v) · n_2 > 0, n_1, n_2 the two faces' outward normals) is seen by the fluid beside either face. The rules:

- ``face`` (model/filling.py, the rule kept): the mirror image in the nearer face, L_g = I - 2 n n^T;
- ``point``: the point image through the corner, x_m = 2 v - x_g, L_g = -I (the two faces' mirrors in turn);
- ``split``: two ghosts at x_g (the second 1e-6 dx deeper into the wedge: no pair at r = 0), each of volume
  dx^d / 2, one with either face's mirror image (the fluid sees the average of the two images);
- ``split-weighted``: as ``split`` with the volumes w_1 dx^d and (1 - w_1) dx^d, w_1 = s_2 / (s_1 + s_2), s_k the
  ghost's distance beyond face k's line (the nearer face's image weighs more; w_1 = 1/2 on the bisector);
- ``face-mls2``: the ``face`` rule with every ghost's state from the quadratic MLS (``ghost_wall(order=2)``).

Each rule runs ``examples/l_room_rigid.toml`` and ``examples/l_room_release.toml`` with ``--modes 5`` at the
given spacings (the same run as ``warp-acoustics run FILE --modes 5 --dx DX``, the rule applied to the filling
before its wall is made) and records each tabulated line's measured / exact - 1 (metrics.json's rel_error;
``line_of`` where the line has no peak of its own) and the run's status.

    python -m benchmarks.reentrant_corner --out results/reentrant_corner

Writes ``reentrant_corner.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
from pathlib import Path

import numpy as np

from warp_acoustics.command import run_file
from warp_acoustics.model import filling

RULES = ("face", "point", "split", "split-weighted", "face-mls2")


def reentrant_corners(domain):
    """(vertices (K, 2), outward normals (K, 2, 2) of the incoming and outgoing faces) of a polygon's re-entrant
    vertices (the boundary, fluid on its left, turns right)."""
    import shapely
    from shapely.geometry.polygon import orient

    pos, nrm = [], []
    for poly in getattr(domain.geometry, "geoms", [domain.geometry]):
        poly = orient(poly, 1.0)
        for ring in [poly.exterior, *poly.interiors]:
            r = shapely.get_coordinates(ring)[:-1]
            e_in = r - np.roll(r, 1, axis=0)
            e_out = np.roll(r, -1, axis=0) - r
            e_in /= np.linalg.norm(e_in, axis=1)[:, None]
            e_out /= np.linalg.norm(e_out, axis=1)[:, None]
            turn = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
            right = lambda e: np.stack([e[:, 1], -e[:, 0]], axis=1)  # noqa: E731  (outward, fluid on the left)
            sel = turn < -1e-9
            pos.append(r[sel])
            nrm.append(np.stack([right(e_in[sel]), right(e_out[sel])], axis=1))
    return np.concatenate(pos).reshape(-1, 2), np.concatenate(nrm).reshape(-1, 2, 2)


def apply_rule(f: filling.Filling, rule: str) -> filling.Filling:
    """``f`` with its cut-wedge ghosts given ``rule`` (module doc); ``face`` returns ``f`` unchanged."""
    if rule in ("face", "face-mls2"):
        return f
    verts, normals = reentrant_corners(f.domain)
    cols = ("ghost_x", "ghost_volume", "ghost_sd", "closest", "normal", "mirror", "maps", "at_corner")
    add = {k: [] for k in cols}
    for v, (n1, n2) in zip(verts, normals):
        r = f.ghost_x - v
        s1, s2 = r @ n1, r @ n2
        cut = np.nonzero((s1 > 1e-9 * f.dx) & (s2 > 1e-9 * f.dx))[0]
        if rule == "point":
            f.mirror[cut] = 2.0 * v - f.ghost_x[cut]
            f.maps[cut] = -np.eye(2)
            f.at_corner[cut] = True
            continue
        w1 = np.full(cut.size, 0.5) if rule == "split" else s2[cut] / (s1[cut] + s2[cut])
        g = f.ghost_x[cut]
        into = (n1 + n2) / np.linalg.norm(n1 + n2)
        for k, (n, s, w) in enumerate(((n1, s1[cut], w1), (n2, s2[cut], 1.0 - w1))):
            vals = dict(ghost_x=g + k * 1e-6 * f.dx * into, ghost_volume=f.ghost_volume[cut] * w, ghost_sd=s.copy(),
                        closest=g - s[:, None] * n, normal=np.tile(n, (cut.size, 1)), mirror=g - 2.0 * s[:, None] * n,
                        maps=np.tile(np.eye(2) - 2.0 * np.outer(n, n), (cut.size, 1, 1)),
                        at_corner=np.zeros(cut.size, dtype=bool))
            if k == 0:                                          # the ghost itself takes face 1's image
                for name, val in vals.items():
                    getattr(f, name)[cut] = val
            else:                                               # a second ghost at its place, face 2's
                for name, val in vals.items():
                    add[name].append(val)
    for name in cols:
        if add[name]:
            setattr(f, name, np.concatenate([getattr(f, name), *add[name]]))
    return f


@contextlib.contextmanager
def ghost_rule(rule: str):
    """Within the block, every filling made (filling.fill) gets ``rule`` at its re-entrant corners (``face-mls2``:
    and every ghost wall made, filling.ghost_wall, the quadratic MLS)."""
    plain, plain_wall = filling.fill, filling.ghost_wall

    def fill(domain, dx, radius, origin=None):
        return apply_rule(plain(domain, dx, radius, origin), rule)

    def wall(*args, **kw):
        return plain_wall(*args, **dict(kw, order=2))

    filling.fill = fill
    if rule == "face-mls2":
        filling.ghost_wall = wall
    try:
        yield
    finally:
        filling.fill, filling.ghost_wall = plain, plain_wall


def measure(example: str, dx: float, rule: str, out: Path) -> dict:
    run_out = out / f"{Path(example).stem}_{rule}_{dx:g}"
    with ghost_rule(rule):
        rc = run_file(example, ["--modes", "5", "--dx", str(dx), "--out", str(run_out), "--quiet", "--no-figures",
                                "--overwrite"])
    m = json.loads((run_out / "metrics.json").read_text()) if (run_out / "metrics.json").exists() else {}
    rows = [dict(n=r.get("n"), rel_error=r.get("rel_error"), line_of=r.get("line_of")) for r in m.get("modes", [])
            if "f_exact_hz" in r]
    return dict(example=example, dx=dx, rule=rule, rc=rc, status=m.get("status"), modes=rows,
                worst_mode_error_rel=m.get("worst_mode_error_rel"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--rules", nargs="+", default=list(RULES), choices=RULES)
    ap.add_argument("--rigid-dx", type=float, nargs="+", default=[0.09309])
    ap.add_argument("--release-dx", type=float, nargs="+", default=[0.05561])
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for example, dxs in (("examples/l_room_rigid.toml", args.rigid_dx), ("examples/l_room_release.toml",
                                                                         args.release_dx)):
        for dx in dxs:
            for rule in args.rules:
                row = measure(example, dx, rule, out)
                rows.append(row)
                lines = " ".join(f"{r['rel_error']:+.2e}" + ("*" if r["line_of"] is not None else "")
                                 for r in row["modes"])
                print(f"{Path(example).stem} dx = {dx:g} {rule:>14}: {row['status']}, {lines}", flush=True)
    (out / "reentrant_corner.json").write_text(json.dumps(rows, indent=1))
    print("(*: no line of its own; the nearest measured line, another mode's)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
