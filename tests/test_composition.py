"""Which features compose: every meaningful pair of feature values, run in tiny scenes (docs/composition.md).

The features (tests/composition_cells.py, FACTORS): source {point source, driven
zone, transparent zone, moving point source, piston (a moving wall closing the low
end)} x boundary {rigid wall, release wall, impedance wall, damping layer, PML,
open end (the particles just end)} x media {one, several} x option {KGC, linear,
diffusion} x order {2, 4} x output {probes, field files, animation} x ranks {1, 2}
x checkpoint {none, checkpoint/resume}, in each dimension d = 1, 2, 3. The whole
product is 8640 cells per d; a pairwise covering
array (composition_cells.pairwise, greedy and deterministic) holds every pair of
values in a few rows per d instead. Each row is a tiny scene run to its end: the
state must be finite and not at rest (the source reached the fluid); a row on
2 ranks runs in one ``mpiexec -n 2`` process (all such rows in a row) and must give
the single process's state, probes, frames and field files bit for bit; a row with
checkpoint/resume hands over the checkpoint at step CHECK and a fresh simulation
resumed from it must end bit-identical to the run never stopped.

KNOWN_REFUSALS is today's list of the combinations the library refuses (a
ConfigError) or has no way to express (a solver lacks a feature: composition_cells.ABSENT).
The covering array avoids them, and each is run in a cell of its own, where it must
still be refused with the recorded message. So the set of refusals is exactly this
list: a newly landed feature that removes a refusal makes its cell run and this test
fail until the entry is deleted here (and HOW in composition_cells.py tells how the
feature is built, and docs/composition.md is written again); a change that adds a
refusal fails the row that holds it. IMPOSSIBLE lists the pairs that cannot exist in
physics (with the reason): they are not run.

    WA_WRITE_COMPOSITION=1 .venv/bin/python -m pytest tests/test_composition.py   # writes docs/composition.md

(otherwise the table goes to the test's temporary folder).
"""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import composition_cells as cc
from test_distributed import MISSING, ROOT, TIMEOUT, _env, _mpiexec


@dataclass(frozen=True)
class Refusal:
    """A combination refused today: ``when`` {feature or "dim": value or tuple of values}, and how it says so."""

    key: str
    when: dict
    kind: str  # "refused" (a ConfigError of the library) or "absent" (no solver has the features)
    says: str  # the start of (a part of) the message
    note: str = ""  # what the table says besides the message (the scene's part in it), or nothing

    def matches(self, cell: dict) -> bool:
        return all(k in cell and cell[k] in (v if isinstance(v, tuple) else (v,)) for k, v in self.when.items())


ALL = (1, 2, 3)
ZONES = ("driven zone", "transparent zone")
FIXED_WALLS = ("rigid wall", "release wall", "impedance wall")
KNOWN_REFUSALS = [
    # δρ jumps at an interface where p is continuous: diffusing δρ there would move mass across it
    # (solver.Simulation refuses it; a form that diffuses a continuous field is not built)
    Refusal("media-diffusion", dict(dim=ALL, media="several media", option="diffusion"), "refused",
            "regions: density diffusion takes one medium"),
    # order 4 (docs/high_order.md): its fitted stencil is the interior's only on a lattice continued by
    # periodicity or plane mirror walls
    Refusal("order4-zones", dict(dim=ALL, source=ZONES, order="4"), "refused", "order: 4 takes no layers or zones"),
    Refusal("order4-layers", dict(dim=ALL, boundary=("damping layer", "PML"), order="4"), "refused",
            "order: 4 takes no layers or zones"),
    Refusal("order4-open", dict(dim=ALL, boundary="open end", order="4"), "refused",
            "order: 4 needs every face of the box periodic or closed by a plane mirror wall"),
    Refusal("order4-impedance", dict(dim=ALL, boundary="impedance wall", order="4"), "refused",
            "order: 4 takes rigid and release walls"),
    # the second medium is faster (510 against 340 m/s); order 4 takes interfaces of one sound speed
    Refusal("order4-media", dict(dim=ALL, media="several media", order="4"), "refused",
            "order: 4 across an interface takes media of one sound speed",
            "the second medium's c0 is not the first's; media of one c0 run at order 4"),
    Refusal("order4-diffusion", dict(dim=ALL, option="diffusion", order="4"), "refused",
            "order: 4 takes density diffusion only with an interpolated-ghost wall"),
    Refusal("order4-ranks", dict(dim=ALL, ranks=2, order="4"), "refused", "order: 4 runs on one process for now"),
    # impedance walls (docs/impedance_walls.md)
    Refusal("impedance-media", dict(dim=ALL, boundary="impedance wall", media="several media"), "refused",
            "regions: an impedance wall takes one medium"),
    Refusal("impedance-ranks", dict(dim=ALL, boundary="impedance wall", ranks=2), "refused",
            "walls: an impedance wall runs on one process for now"),
    # moving point sources (docs/moving_sources.md)
    Refusal("moving-source-ranks", dict(dim=ALL, source="moving point source", ranks=2), "refused",
            "sources: a moving source runs on one rank"),
    # the piston, a moving wall (docs/moving_walls.md)
    Refusal("piston-walls", dict(dim=ALL, source="piston", boundary=FIXED_WALLS), "refused",
            "walls: a moving wall runs without fixed walls or source zones"),
    Refusal("piston-media", dict(dim=ALL, source="piston", media="several media"), "refused",
            "regions: a moving wall takes one medium"),
    Refusal("piston-ranks", dict(dim=ALL, source="piston", ranks=2), "refused", "walls: a moving wall runs on one rank"),
    # order 4 needs the far end closed by a plane mirror wall (order4-open, order4-layers), which a moving wall
    # takes none of beside it (piston-walls): no boundary takes both; its cell has the rigid wall
    Refusal("piston-order4", dict(dim=ALL, source="piston", order="4"), "refused",
            "walls: a moving wall runs without fixed walls or source zones",
            "order 4 needs the far end closed by a plane mirror wall (order4-open, order4-layers), which the moving "
            "wall refuses beside it: no boundary takes both (the cell: the rigid wall)"),
]

# pairs that cannot exist in physics: {"when": {...}, "why": reason}; none of today's pairs is such a pair
# (every source, boundary, medium, option and output has a meaning in every dimension and with each other)
IMPOSSIBLE: list = []

BUDGET_NOTE = "tiny scenes: a few hundred particles, 40 steps"


def refusal_of(cell):
    return next((r for r in KNOWN_REFUSALS if r.matches(cell)), None)


def impossible_of(cell):
    return next((r for r in IMPOSSIBLE if all(cell.get(k) in (v if isinstance(v, tuple) else (v,))
                                              for k, v in r["when"].items())), None)


def allowed(dim):
    return lambda partial: refusal_of({"dim": dim, **partial}) is None and impossible_of({"dim": dim, **partial}) is None


def covering_rows():
    """{d: rows} of the covering array (each row a cell with its ``dim``), and the unreachable pairs."""
    rows, unreachable = {}, {}
    for d in cc.DIMS:
        r, u = cc.pairwise(cc.FACTORS, allowed(d))
        rows[d] = [{"dim": d, **row} for row in r]
        unreachable[d] = u
    return rows, unreachable


def refusal_cells():
    """One cell per known refusal and dimension: its features, the others the first values no other refusal holds."""
    cells = []
    for r in KNOWN_REFUSALS:
        dims = r.when["dim"] if isinstance(r.when["dim"], tuple) else (r.when["dim"],)
        for d in dims:
            for choice in itertools.product(*[v if isinstance(v, tuple) else (v,) for k, v in r.when.items()
                                              if k != "dim"]):
                cell = {"dim": d, **dict(zip([k for k in r.when if k != "dim"], choice))}
                for f, values in cc.FACTORS.items():
                    if f in cell:
                        continue
                    # a value no other refusal holds, where there is one (else the first)
                    before = {o.key for o in KNOWN_REFUSALS if o is not r and o.matches(cell)}
                    cell[f] = next((v for v in values if {o.key for o in KNOWN_REFUSALS if o is not r and
                                                          o.matches({**cell, f: v})} == before), values[0])
                cells.append((r, {"dim": d, **{f: cell[f] for f in cc.FACTORS}}))
    return cells


def test_the_covering_array_holds_every_pair_not_refused_and_the_refusals_every_other():
    """Independent of the generator: enumerate every pair of feature values in every d; it lies in a row
    of the covering array, or a known refusal (or an impossibility) holds it."""
    rows, unreachable = covering_rows()
    names = list(cc.FACTORS)
    for d in cc.DIMS:
        assert not unreachable[d], unreachable[d]
        held = set().union(*[cc.pairs_of(r, names) for r in rows[d]])
        for a, b in itertools.combinations(names, 2):
            for va, vb in itertools.product(cc.FACTORS[a], cc.FACTORS[b]):
                pair = {"dim": d, a: va, b: vb}
                if ((a, va), (b, vb)) not in held:
                    assert refusal_of(pair) or impossible_of(pair), f"{d}D: {a}={va}, {b}={vb} is in no row"
        for r in rows[d]:
            assert refusal_of(r) is None and impossible_of(r) is None, r
    # the rows are few: far fewer than the product of the values (8640 per d)
    assert all(len(rows[d]) <= 40 for d in cc.DIMS), {d: len(rows[d]) for d in cc.DIMS}


def test_pairwise_covers_a_small_product_in_the_fewest_rows_a_greedy_search_finds():
    """The generator on a product whose optimum is known: 3 binary features need 4 rows (not 8), and a
    refused pair is held by no row."""
    f = {"a": (0, 1), "b": (0, 1), "c": (0, 1)}
    rows, unreachable = cc.pairwise(f, lambda r: True)
    assert len(rows) == 4 and not unreachable
    held = set().union(*[cc.pairs_of(r, list(f)) for r in rows])
    assert len(held) == 12  # 3 feature pairs x 4 value pairs
    rows, _ = cc.pairwise(f, lambda r: not (r.get("a") == 1 and r.get("b") == 1))
    assert all(not (r["a"] == 1 and r["b"] == 1) for r in rows)
    assert cc.pairwise(f, lambda r: True) == cc.pairwise(f, lambda r: True)  # deterministic


# -- the runs ------------------------------------------------------------------------------------

DRIVER = r"""
import json, sys, warnings
from pathlib import Path
sys.path.insert(0, "tests")
warnings.filterwarnings("ignore")
import warp as wp
wp.config.quiet = True
wp.config.log_level = 30
from warp_acoustics.parallel import distributed
import composition_cells as cc
cells, folder = json.loads(sys.argv[1]), Path(sys.argv[2])
comm = distributed.world()
out = []
for k, cell in enumerate(cells):
    r = cc.attempt(cell, folder / f"cell{k}", comm=comm)
    out.append(r)
if comm.Get_rank() == 0:
    cc.save_records(out, folder / "ranks")
    print(json.dumps([r["status"] for r in out]), flush=True)
"""


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    folder = tmp_path_factory.mktemp("composition")
    rows, _ = covering_rows()
    t0 = time.perf_counter()
    ran = {}
    rendered = set()
    for d in cc.DIMS:
        for k, cell in enumerate(rows[d]):
            render = cell["output"] == "animation" and d not in rendered  # one GIF per d: the drawing is shared
            rendered |= {d} if render else set()
            ran[(d, k)] = cc.attempt(cell, folder / f"{d}d_{k}", render=render)
    # a refusal on 2 ranks is the distributed solver's: its cell runs in the mpiexec below (None until then)
    refused = [(r, cell, None if cell["ranks"] == 2 else cc.attempt(cell, folder / f"refusal_{i}"))
               for i, (r, cell) in enumerate(refusal_cells())]
    single_s = time.perf_counter() - t0
    two = [(d, k) for d in cc.DIMS for k, cell in enumerate(rows[d]) if cell["ranks"] == 2]
    two_refused = [i for i, (r, cell, res) in enumerate(refused) if res is None]
    ranks = {}
    ranks_error = None
    if MISSING is None and (two or two_refused):
        mpi = folder / "mpi"
        mpi.mkdir()
        cells = [rows[d][k] for d, k in two] + [refused[i][1] for i in two_refused]
        proc = subprocess.run([_mpiexec(), "-n", "2", sys.executable, "-c", DRIVER, json.dumps(cells), str(mpi)],
                              cwd=ROOT, capture_output=True, text=True, timeout=3 * TIMEOUT, env=_env())
        if proc.returncode == 0:
            records = cc.load_records(mpi / "ranks")
            ranks = dict(zip(two, records))
            for (d, k), i in zip(two, range(len(two))):
                ranks[(d, k)]["folder"] = mpi / f"cell{i}"
            for i, res in zip(two_refused, records[len(two):]):
                refused[i] = refused[i][:2] + (res,)
        else:
            ranks_error = proc.stderr[-3000:]
    return dict(rows=rows, ran=ran, refused=refused, ranks=ranks, ranks_error=ranks_error, folder=folder,
                seconds=time.perf_counter() - t0, single_s=single_s)


def _label(cell):
    return f"{cell['dim']}D " + ", ".join(str(cell[f]) for f in cc.FACTORS)


def test_every_cell_expected_to_run_runs_to_a_finite_end_and_not_at_rest(table):
    bad = []
    for (d, k), r in table["ran"].items():
        cell = table["rows"][d][k]
        if r["status"] != "ran":
            bad.append(f"{_label(cell)}: {r['status']}: {r['messages']} (a new refusal? see KNOWN_REFUSALS)")
            continue
        res = r["result"]
        assert res["steps"] == cc.STEPS, _label(cell)
        for key in ("drho", "u", "p"):
            assert np.all(np.isfinite(res[key])), f"{_label(cell)}: {key} not finite"
        assert np.max(np.abs(res["p"])) > 0.0, f"{_label(cell)}: the fluid is at rest (no source reached it)"
        if cell["output"] == "probes":
            assert res["probe_p"] is not None and np.all(np.isfinite(res["probe_p"])), _label(cell)
            assert res["probe_p"].shape[0] == cc.STEPS // 2 + 1 and np.max(np.abs(res["probe_p"])) > 0, _label(cell)
        if cell["output"] == "field files":
            vtu = [f for f in res["files"] if f.endswith(".vtu")]
            assert len(vtu) == cc.STEPS // cc.CHECK, (_label(cell), res["files"])
        if cell["output"] == "animation":
            assert res["frames"].shape == (cc.STEPS // cc.CHECK, res["n"]), _label(cell)
            assert np.all(np.isfinite(res["frames"])), _label(cell)
    assert not bad, "\n".join(bad)
    for d in cc.DIMS:  # the animation was drawn once per d
        gifs = [r["result"]["files"] for (dd, k), r in table["ran"].items() if dd == d and r["status"] == "ran"
                and table["rows"][d][k]["output"] == "animation"]
        assert any(any(f.endswith(".gif") for f in files) for files in gifs), d


def _same(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.tobytes() == b.tobytes(), f"{what} differs"


def test_a_resumed_run_ends_bit_identical_to_the_run_never_stopped(table):
    checked = 0
    for (d, k), r in table["ran"].items():
        cell = table["rows"][d][k]
        if cell["checkpoint"] != "checkpoint/resume" or r["status"] != "ran":
            continue
        res = r["result"]
        assert res["resumed"]["step"] == cc.CHECK, _label(cell)
        _same(res["drho"], res["resumed"]["drho"], f"{_label(cell)}: drho")
        _same(res["u"], res["resumed"]["u"], f"{_label(cell)}: u")
        if res["probe_p"] is not None:
            _same(res["probe_p"], res["resumed"]["probe_p"], f"{_label(cell)}: probes")
        checked += 1
    assert checked >= len(cc.DIMS)


@pytest.mark.skipif(MISSING is not None, reason=MISSING or "")
def test_two_ranks_give_the_single_process_result_bit_for_bit(table):
    assert table["ranks_error"] is None, table["ranks_error"]
    assert table["ranks"], "no cell on 2 ranks"
    for (d, k), many in table["ranks"].items():
        cell, one = table["rows"][d][k], table["ran"][(d, k)]
        assert many["status"] == one["status"] == "ran", (_label(cell), many["messages"], one["messages"])
        a, b = one["result"], many["result"]
        for key in ("drho", "u", "p"):
            _same(a[key], b[key], f"{_label(cell)}: {key}")
        if a["probe_p"] is not None:
            _same(a["probe_p"], b["probe_p"], f"{_label(cell)}: probes")
        if a["frames"] is not None:
            _same(a["frames"], b["frames"], f"{_label(cell)}: animation frames")
        if a["resumed"] is not None:
            _same(a["resumed"]["drho"], b["resumed"]["drho"], f"{_label(cell)}: resumed drho")
        vtu = [f for f in a["files"] if f.endswith(".vtu")]
        assert vtu == [f for f in b["files"] if f.endswith(".vtu")], _label(cell)
        one_dir = table["folder"] / f"{d}d_{k}" / "fields"
        for f in vtu:
            assert (one_dir / f).read_bytes() == (many["folder"] / "fields" / f).read_bytes(), (_label(cell), f)


def test_the_refusals_are_exactly_the_known_ones(table):
    """Each known refusal's cell is still refused, with its message. A cell that now runs means a feature
    landed: delete its entry from KNOWN_REFUSALS (and write docs/composition.md again)."""
    now_runs, wrong = [], []
    for r, cell, res in table["refused"]:
        if res is None:  # on 2 ranks, and no mpiexec here (else the MPI run failed: the ranks test says why)
            assert MISSING is not None or table["ranks_error"] is not None, (r.key, _label(cell))
            continue
        if res["status"] == "ran":
            now_runs.append(f"{r.key}: {_label(cell)} runs now: delete it from KNOWN_REFUSALS")
        elif res["status"] != r.kind or not any(r.says in m for _, m in res["messages"]):
            wrong.append(f"{r.key}: {_label(cell)}: {res['status']} {res['messages']}, recorded: {r.kind} "
                         f"{r.says!r}")
    assert not now_runs and not wrong, "\n".join(now_runs + wrong)


# -- the table -----------------------------------------------------------------------------------


def _commit():
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def markdown(table) -> str:
    rows, ran = table["rows"], table["ran"]
    names = list(cc.FACTORS)
    lines = [
        "# Which features compose",
        "",
        "Produced by `tests/test_composition.py` (do not edit by hand):",
        "",
        "    WA_WRITE_COMPOSITION=1 .venv/bin/python -m pytest tests/test_composition.py",
        "",
        f"at commit `{_commit()}`, on the CPU, {BUDGET_NOTE}. The features: source (point source, driven "
        "zone, transparent zone, moving point source, piston: a moving rigid wall closing the low end) x boundary "
        "(rigid wall, release wall, impedance wall, damping layer, PML, open end: the particles just end) x media "
        "(one, several) x option (KGC, linear, diffusion) x order (2, 4: `SolverConfig.order`) x output (probes, "
        "field files, animation) x ranks (1, 2) x "
        "checkpoint/resume, in d = 1, 2, 3: a pairwise covering array (every pair of values in some row; "
        "built greedily and deterministically, `tests/composition_cells.py`), each row a tiny scene run to its "
        "end. A row runs if its state ends finite and not at rest; on 2 ranks it must equal 1 rank bit for bit "
        "(state, probes, animation frames, field files), and with checkpoint/resume a fresh run resumed from the "
        "checkpoint at step 10 must end bit-identical to the run never stopped. Every row runs on the one "
        "solver, `solver.Simulation` (`DistributedSimulation` on 2 ranks), in 1D too, with the neighbour structure "
        "`auto` chooses (the structure column: the one that ran). N counts the real particles of the final state "
        "(the walls' ghosts are not in it).",
        "",
        f"The scene: a duct along axis 0 from 0 to L = {', '.join(f'{cc.LENGTH[d]:g}' for d in cc.DIMS)} m in "
        f"1D, 2D, 3D (periodic across in 2D/3D); a point source at "
        f"{', '.join(f'{cc.SOURCE_AT[d]:g}' for d in cc.DIMS)} m, a moving one starting there towards the low end at {-cc.SOURCE_VELOCITY:g} m/s (Mach 0.05, spread "
        "over the kernel's h: a moving source needs a periodic axis longer than two of its supports), a zone below "
        "x = 0, or the piston half a spacing below x = 0 (a velocity pulse of "
        f"{cc.PISTON[0]:g} m/s peak over {cc.PISTON[1] * 1e3:g} ms: it covers one particle), with particles behind it "
        "for its ghosts (its pressure, about rho0 c0 times its velocity, is thousands of pascals where the others' "
        "are about one: the equations are linear). The moving wall is a source, not a boundary: it runs without "
        "point sources, zones or fixed walls beside it, so at the high end nothing could drive the duct, while at "
        "the low end its motion drives it. The boundary at the high end (the impedance wall's Z = "
        f"{cc.IMPEDANCE:g} rho0 c0); the second medium faster ({cc.SECOND[0]:g} m/s) and denser beyond L/2. At "
        "order 4 a rigid wall closes the low end of a point source's duct half a spacing below its first particle "
        "(order 4 takes no open face). The new solver's features not in the table: shaped domains (the ghost "
        "walls of `model/shapes.py` and `model/filling.py`) fill a closed shape's lattice, which has no periodic "
        "axis and takes no plane walls, zones, layers across it or ranks beside it (docs/shaped_domains.md): the "
        "duct, open along x and periodic across, cannot hold one, and a domain of its own would be a second scene "
        "family rather than a value of these features.",
        "",
        "This table checks composition, not accuracy: the errors against exact solutions are the other tests' "
        "(test_one_way, test_analytic_nd, test_boundaries_nd, test_interface, test_point_sources, ...).",
        "",
    ]
    n_run = sum(1 for r in ran.values() if r["status"] == "ran")
    lines += [f"## Cells that run ({n_run} of {len(ran)} rows)", "",
              "| # | d | " + " | ".join(names) + " | solver | structure | N | max abs p (Pa) | checked |",
              "|---|---|" + "---|" * len(names) + "---|---|---|---|---|"]
    for d in cc.DIMS:
        for k, cell in enumerate(rows[d]):
            r = ran[(d, k)]
            res = r["result"]
            checks = []
            if res is not None:
                checks.append("finite")
                if cell["ranks"] == 2 and (d, k) in table["ranks"]:
                    checks.append("= 1 rank")
                if cell["checkpoint"] != "none":
                    checks.append("resume = run")
            lines.append(f"| {d}.{k + 1} | {d} | " + " | ".join(str(cell[f]) for f in names) + " | "
                         + (f"{cc.SOLVER_NAMES[r['solver']]} | {res['structure']} | {res['n']} | "
                            f"{np.max(np.abs(res['p'])):.3g} | {', '.join(checks)} |" if res is not None
                            else f"{r['status']}: {r['messages']} | | | | |"))
    lines += ["", f"## Refused today ({len(KNOWN_REFUSALS)} combinations)", "",
              "Each is run in a cell of its own (the other features: the first values no other refusal holds) and "
              "must still be refused with this message; the goal is none.", "",
              "| key | combination | how | message | cell run |", "|---|---|---|---|---|"]
    for r in KNOWN_REFUSALS:
        combo = ", ".join(f"{k} {'/'.join(map(str, v)) if isinstance(v, tuple) else v}" for k, v in r.when.items())
        got = [res for rr, cell, res in table["refused"] if rr is r and res is not None]
        msg = "; ".join(dict.fromkeys(m for res in got for _, m in res["messages"])) or "(not run: no mpiexec)"
        cell = next(cell for rr, cell, res in table["refused"] if rr is r)
        how = ("ConfigError" if r.kind == "refused" else "no solver has both") + (f" ({r.note})" if r.note else "")
        lines.append(f"| {r.key} | {combo} | {how} | {msg} | {_label(cell)} |")
    lines += ["", "## Impossible in physics", ""]
    if IMPOSSIBLE:
        lines += [f"- {r['when']}: {r['why']}" for r in IMPOSSIBLE]
    else:
        lines.append("None: every source, boundary, medium, option, order and output has a meaning in every "
                     "dimension "
                     "and with every other (a plane-wave zone travels along the open axis 0 towards the boundary at "
                     "its far end; the periodic cross-section of 2D/3D is a duct's).")
    lines += ["", "## Pairs, per dimension", "",
              "Each pair of values of two features: `+` runs (in a row above), a key: refused (the table above).", ""]
    values = [(f, v) for f in names for v in cc.FACTORS[f]]
    for d in cc.DIMS:
        held = set().union(*[cc.pairs_of(rows[d][k], names) for k in range(len(rows[d]))
                             if ran[(d, k)]["status"] == "ran"])
        n_pairs = n_ok = 0
        lines += [f"### {d}D", "", "| | " + " | ".join(cc.SHORT[v] for _, v in values) + " |",
                  "|---|" + "---|" * len(values)]
        for fa, va in values:
            cells = []
            for fb, vb in values:
                if fa == fb:
                    cells.append("")
                    continue
                a, b = sorted([(fa, va), (fb, vb)], key=lambda p: (names.index(p[0]), cc.FACTORS[p[0]].index(p[1])))
                ref = refusal_of({"dim": d, a[0]: a[1], b[0]: b[1]})
                if (a, b) in held:
                    cells.append("+")
                    n_ok += 1
                else:
                    cells.append(ref.key if ref else "?")
                n_pairs += 1
            lines.append(f"| {cc.SHORT[va]} | " + " | ".join(cells) + " |")
        lines += ["", f"{n_ok // 2} of {n_pairs // 2} pairs run in {d}D.", ""]
    lines += [f"The test took {table['seconds']:.0f} s here ({table['single_s']:.0f} s in one process, the rest "
              f"the 2-rank rows in one `mpiexec -n 2`).", ""]
    return "\n".join(lines)


def test_the_table_is_written(table, tmp_path):
    text = markdown(table)
    target = (Path(ROOT) / "docs" / "composition.md") if os.environ.get("WA_WRITE_COMPOSITION") == "1" else (
        tmp_path / "composition.md")
    from warp_acoustics.io import files

    with files.atomic_file(target, "w") as f:
        f.write(text)
    assert "| ? |" not in text, "a pair neither runs nor is a known refusal"
