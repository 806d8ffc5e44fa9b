"""The package's layout: imports of its own modules sit at module level, and they form no cycle.

A function-local import of a package module hides a dependency (and, often, a cycle the
layout should not have). Only those that keep an optional dependency out of the import of
the package may stay inside functions: they are listed in ALLOWED_LOCAL with the reason.
The cycle check walks the module-level imports (relative and absolute ones of the package),
as tools/cycles.py does, and finds the strongly connected components (Tarjan).
"""

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "warp_acoustics"

# (module, imported package module) pairs allowed inside a function, each with its reason: none. The optional
# dependencies (mpi4py in parallel/distributed.py and parallel/halo.py, meshio,
# imageio_ffmpeg, matplotlib in io/output.py and io/plotting.py, tqdm in io/progress.py) are
# third-party imports, made lazily inside the package modules that use them.
ALLOWED_LOCAL: dict = {}


def _modules() -> dict:
    """{dotted name: path} of every module of the package."""
    mods = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = path
    return mods


def _imported(name: str, path: Path, node, mods: dict) -> set:
    """The package modules an import statement ``node`` of module ``name`` (at ``path``) loads."""
    out = set()
    if isinstance(node, ast.ImportFrom):
        if node.level:
            base = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
            base = base[:len(base) - node.level + 1]
            mod = ".".join(base + ([node.module] if node.module else []))
        else:
            mod = node.module or ""
        for a in node.names:
            if f"{mod}.{a.name}" in mods:
                out.add(f"{mod}.{a.name}")
        if not out and mod in mods:
            out.add(mod)
    elif isinstance(node, ast.Import):
        out |= {a.name for a in node.names if a.name in mods}
    return out - {name}


def _trees(mods: dict) -> dict:
    return {name: ast.parse(path.read_text(encoding="utf-8")) for name, path in mods.items()}


def local_imports(mods: dict, trees: dict) -> set:
    """{(module, imported package module, line)} of the package imports inside functions or classes."""
    out = set()
    for name, tree in trees.items():
        top = {id(n) for n in tree.body}
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)) and id(node) not in top:
                for dep in _imported(name, mods[name], node, mods):
                    out.add((name, dep, node.lineno))
    return out


def import_cycles(graph: dict) -> list:
    """The strongly connected components of more than one module of ``graph`` {module: set of modules}."""
    index, low, stack, on, sccs = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                sccs.append(sorted(comp))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10000))
    try:
        for v in sorted(graph):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return sccs


def module_graph(mods: dict, trees: dict) -> dict:
    """{module: the package modules its module-level statements import}."""
    return {name: set().union(set(), *(_imported(name, mods[name], n, mods) for n in tree.body))
            for name, tree in trees.items()}


def test_no_function_local_import_of_a_package_module():
    mods = _modules()
    found = local_imports(mods, _trees(mods))
    bad = sorted(f"{m}:{line} imports {dep}" for m, dep, line in found if (m, dep) not in ALLOWED_LOCAL)
    assert not bad, "move these imports to module level (or allow one that avoids an optional dependency):\n" + \
        "\n".join(bad)


def test_no_module_level_import_cycle():
    mods = _modules()
    assert import_cycles(module_graph(mods, _trees(mods))) == []


def test_the_checks_see_a_local_import_and_a_cycle():
    """The two checks on a made-up pair of modules: a local import is found, a cycle is found."""
    a = ast.parse("from . import b\n")
    b = ast.parse("def f():\n    from .a import g\n")
    mods = {"pkg": Path("pkg/__init__.py"), "pkg.a": Path("pkg/a.py"), "pkg.b": Path("pkg/b.py")}
    trees = {"pkg": ast.parse(""), "pkg.a": a, "pkg.b": b}
    assert local_imports(mods, trees) == {("pkg.b", "pkg.a", 2)}
    assert import_cycles(module_graph(mods, trees)) == []
    trees["pkg.b"] = ast.parse("from .a import g\n")
    assert import_cycles(module_graph(mods, trees)) == [["pkg.a", "pkg.b"]]


def test_importing_the_package_and_its_command_line_loads_no_mpi():
    """mpi4py is optional: parallel/distributed.py imports it when a run spans several ranks, not before."""
    code = "import sys, warp_acoustics, warp_acoustics.cli, warp_acoustics.command; print('mpi4py' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=PACKAGE.parent,
                         check=True)
    assert out.stdout.strip() == "False"
