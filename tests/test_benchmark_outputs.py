"""A benchmark run with no flags writes under results/, never over the tracked files of docs/.

``python -m benchmarks.NAME`` once rewrote docs/data and docs/figures when run
with its defaults (issue 25). Each benchmark's output flags (``--out``, ``--data``,
``--figure``, ``--figures``: harness.parser's ``out=`` and the add_argument
defaults) are read from its source without importing it (tests never import the
benchmarks): every default is ``results/...`` or none, and no string in a
benchmark's code (its docstrings aside) names a path under docs/, except the
inputs in :data:`INPUTS`, which are read, not written.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCHMARKS = sorted(p for p in (ROOT / "benchmarks").glob("*.py") if p.stem not in ("__init__", "harness"))
OUTPUT_FLAGS = ("--out", "--data", "--figure", "--figures")
#: (benchmark, flag): a default under docs/ that the benchmark reads and never writes
INPUTS = {("front_law", "--data")}


def output_defaults(source: str) -> dict:
    """{flag: default} of the output flags a benchmark's source declares (None where it has no default)."""
    out = {}
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Call) or not isinstance(node.func, ast.Attribute):
            continue
        kw = {k.arg: k.value for k in node.keywords}
        if node.func.attr == "parser" and getattr(node.func.value, "id", "") == "harness" and "out" in kw:
            out["--out"] = _constant(kw["out"])
        if node.func.attr == "add_argument":
            names = [a.value for a in node.args if isinstance(a, ast.Constant) and isinstance(a.value, str)]
            for flag in names:
                if flag in OUTPUT_FLAGS:
                    out[flag] = _constant(kw["default"]) if "default" in kw else None
    return out


def _constant(node):
    return node.value if isinstance(node, ast.Constant) else ast.unparse(node)


def docs_strings(source: str) -> list:
    """The string constants of the code (docstrings left out) that name a path under docs/."""
    tree = ast.parse(source)
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                docstrings.add(id(first.value))
    return [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
            and id(n) not in docstrings and n.value.lstrip("./").startswith("docs/")]


@pytest.mark.parametrize("path", BENCHMARKS, ids=[p.stem for p in BENCHMARKS])
def test_a_benchmark_with_no_flags_writes_under_results(path):
    source = path.read_text(encoding="utf-8")
    defaults = output_defaults(source)
    bad = {f: d for f, d in defaults.items() if (path.stem, f) not in INPUTS
           and d is not None and not (isinstance(d, str) and d.startswith("results/"))}
    assert bad == {}, f"benchmarks/{path.name}: default output outside results/: {bad}"
    inputs = {defaults.get(f) for b, f in INPUTS if b == path.stem}
    stray = [s for s in docs_strings(source) if s not in inputs]
    assert stray == [], f"benchmarks/{path.name} names docs/ paths in its code: {stray}"


def test_the_reading_finds_the_defaults():
    """The reading sees a harness default, an add_argument default and a docs/ string (it can fail)."""
    src = ('from benchmarks import harness\n'
           'def main(argv=None):\n'
           '    """Writes docs/data/x.json when told."""\n'
           '    ap = harness.parser("x", __doc__, out="docs/data")\n'
           '    ap.add_argument("--figure", default="docs/figures/x.png")\n'
           '    ap.add_argument("--data")\n'
           '    open("docs/data/y.json", "w")\n')
    assert output_defaults(src) == {"--out": "docs/data", "--figure": "docs/figures/x.png", "--data": None}
    assert sorted(docs_strings(src)) == ["docs/data", "docs/data/y.json", "docs/figures/x.png"]
    assert len(BENCHMARKS) > 30
