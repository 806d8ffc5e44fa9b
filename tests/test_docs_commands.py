"""Every command in README.md and docs/*.md runs when pasted into a fresh shell after the README's set-up.

The set-up is the README's two commands (``python3 -m venv .venv && .venv/bin/pip
install ...``), nothing activated: a command names ``.venv/bin/python``,
``.venv/bin/warp-acoustics`` or ``.venv/bin/mpiexec``, never a bare ``python`` or
``warp-acoustics``. The commands are read from the fenced shell blocks, the
indented blocks and the inline code of README.md and docs/*.md (those starting with
``.venv/bin/`` or ``python``, after any ``NAME=value`` assignments); a few usage
patterns (``scenarios.NAME``, ``FILE.toml``, ``…``) are checked for their program only.

Each command is checked without being run: no unquoted shell operator (``|``, ``<``,
``>``, ``;``: ``--end rigid|release`` pasted runs a pipe) and no placeholder (``N``,
``DIR``, ``[--flag]``); the module it names exists (``-m scenarios.X``,
``-m benchmarks.X``, the pytest files, the modules and names a ``-c`` program
imports); every ``--flag`` is one of that program's flags (a scene's from its
``--help``, run in this process; a benchmark's read from its source, not imported);
a scene's command is parsed and its scene and configuration built as the run would
build them, nothing run (``main(argv, setup_only=True)``), so that a bad value or a
run refused up front fails here.
The short ones in :data:`RUN` are run (in a temporary folder, so that what they
write lands there). The others take longer than a test should: each is listed in
``tests/data/docs_commands.json`` with its time (measured, or as the doc states it,
or none where neither is known), and a command in the docs that the file does not
list fails :func:`test_every_long_command_is_listed`, so that the list stays whole.
"""

from __future__ import annotations

import ast
import contextlib
import importlib
import importlib.util
import io
import json
import os
import re
import runpy
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
TIMES = ROOT / "tests" / "data" / "docs_commands.json"
PREFIXES = (".venv/bin/", "python")
SHELL_LANGS = ("", "bash", "sh", "shell", "console")
#: words that mark a usage pattern rather than a command to paste
PATTERN_WORDS = ("scenarios.NAME", "benchmarks.NAME", "run NAME", "FILE.toml", "…")
PROGRAMS = (".venv/bin/python", ".venv/bin/warp-acoustics", ".venv/bin/mpiexec", ".venv/bin/pip")
#: programs of every shell, beside those of the environment
SHELL = ("export", "echo", "timeout")
#: the commands run by this test: each takes about a second or two (an interpreter start and an import)
RUN = (
    ".venv/bin/warp-acoustics scenes",
    ".venv/bin/warp-acoustics run --help",
    ".venv/bin/python -m scenarios.one_way --help",
    ".venv/bin/python -c \"from warp_acoustics import get_kernel as g; from warp_acoustics.physics import accuracy, "
    "stability; print(accuracy.leading_dispersion(g('cubic'), 1.2, 'kgc'), stability.max_stable_cfl(g('cubic'), 1.2, 1, "
    "'kgc'))\"",
)
#: the set-up commands themselves (they make the environment the others run in)
SETUP = ("python3 -m venv .venv",)
DOC_FILES: dict = {}  # filled by the fixture below
ASSIGNMENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*=\S*$")
PLACEHOLDER = re.compile(r"^(?:[A-Z][A-Z0-9_]*|<[^>]*>|\[.*\]?|.*\]|\.\.\.)$")


# ---------------------------------------------------------------------------------------------------- extraction

def _is_command(text: str) -> bool:
    words = text.split()
    while words and ASSIGNMENT.match(words[0]):
        words = words[1:]
    return bool(words) and words[0].startswith(PREFIXES)


def extract(text: str):
    """[(line number, command)] of one Markdown text (fenced shell blocks, indented blocks, inline code)."""
    out = []
    lines = text.splitlines()
    fence, lang, keep = None, "", []  # keep: the lines outside fences, fenced ones blanked (same numbering)
    for n, line in enumerate(lines, 1):
        m = re.match(r"^\s*(```+|~~~+)\s*(\S*)", line)
        if fence is None and m:
            fence, lang = m.group(1), m.group(2).lower()
            keep.append("")
            continue
        if fence is not None:
            if line.strip().startswith(fence):
                fence = None
            elif lang in SHELL_LANGS:
                cmd = line.strip()
                if cmd and not cmd.startswith("#") and (lang or _is_command(cmd)):
                    out.append((n, cmd))
            keep.append("")
            continue
        if re.match(r"^(    |\t)\s*\S", line) and _is_command(line.strip()):
            out.append((n, line.strip()))
            keep.append("")
            continue
        keep.append(line)
    body = "\n".join(keep)
    for m in re.finditer(r"(?<!`)`([^`]+)`(?!`)", body):
        code = " ".join(m.group(1).split())
        if _is_command(code):
            out.append((body.count("\n", 0, m.start()) + 1, code))
    return out


def all_commands():
    """[(where, command)] over README.md and docs/*.md, each ``&&`` or ``;`` part a command of its own; a
    program named alone (```.venv/bin/python```) is a name in the text, not a command."""
    out = []
    for path in DOCS:
        for n, line in extract(path.read_text(encoding="utf-8")):
            for part in split_and(line):
                if len(part.split()) > 1:
                    out.append((f"{path.relative_to(ROOT)}:{n}", part))
    return out


def split_and(line: str):
    """The ``&&``- or ``;``-separated parts of a command line as written (quotes respected), a ``# comment`` dropped."""
    parts, start, quote, i = [], 0, None, 0
    while i < len(line):
        ch = line[i]
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            break
        elif line.startswith("&&", i) or ch == ";":
            parts.append(line[start:i])
            start = i = i + (1 if ch == ";" else 2)
            continue
        i += 1
    parts.append(line[start:i])
    return [p.strip() for p in parts if p.strip()]


def operators(command: str):
    """The unquoted shell operators in ``command`` (|, <, >, ;, &, (, ))."""
    lex = shlex.shlex(command, posix=True, punctuation_chars=True)
    lex.whitespace_split = True
    lex.commenters = "#"
    return [t for t in lex if t and set(t) <= set("|<>;&()")]


def words(command: str):
    """The command's words, leading ``NAME=value`` assignments dropped."""
    w = shlex.split(command, comments=True)
    while w and ASSIGNMENT.match(w[0]):
        w = w[1:]
    return w


def doc_files(folder: Path) -> dict:
    """{"NAME.toml": path}: the scene files the docs write out in ```toml blocks (``name = "NAME"`` in [scene]),
    each saved under ``folder``, so that a command running one a doc asked its reader to write can be checked."""
    out = {}
    for doc in DOCS:
        for m in re.finditer(r"^```toml\n(.*?)^```", doc.read_text(encoding="utf-8"), re.S | re.M):
            name = re.search(r'^name\s*=\s*"([^"]+)"', m.group(1), re.M)
            if name:
                folder.mkdir(parents=True, exist_ok=True)
                path = folder / f"{name.group(1)}.toml"
                path.write_text(m.group(1), encoding="utf-8")
                out[path.name] = path
    return out


COMMANDS = all_commands()
PATTERNS = [(w, c) for w, c in COMMANDS if any(p in c for p in PATTERN_WORDS)]
CONCRETE = [(w, c) for w, c in COMMANDS if (w, c) not in PATTERNS and not c.startswith(SETUP)]


def _id(item):
    return f"{item[0]}:{item[1][:60]}"


# ---------------------------------------------------------------------------------------------------- flags

def scene_flags(name: str) -> str:
    """The ``--help`` text of ``scenarios.<name>``, run in this process (no interpreter start)."""
    def call():
        module = sys.modules.pop(f"scenarios.{name}", None)  # run afresh as __main__, as -m does
        try:
            runpy.run_module(f"scenarios.{name}", run_name="__main__", alter_sys=True)
        finally:
            if module is not None:
                sys.modules[f"scenarios.{name}"] = module

    return _help(call, f"python -m scenarios.{name}")


def file_flags(path: str) -> str:
    """The ``--help`` text of ``warp-acoustics run <path>`` (a scene file)."""
    from warp_acoustics import command

    return _help(lambda: command.run_file(path, ["--help"]), "warp-acoustics")


def _help(call, argv0) -> str:
    old = sys.argv
    sys.argv = [argv0, "--help"]
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            try:
                call()
            except SystemExit:
                pass
    finally:
        sys.argv = old
    return buf.getvalue()


def benchmark_flags(name: str) -> set:
    """The flags of ``benchmarks/<name>.py`` read from its source: its add_argument calls and the harness
    parser's shared flags it asks for (harness.parser's keywords: out, device, precision, quick, replot)."""
    tree = ast.parse((ROOT / "benchmarks" / f"{name}.py").read_text(encoding="utf-8"))
    flags = {"-h", "--help"}
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or not isinstance(node.func, ast.Attribute):
            continue
        if node.func.attr == "add_argument":
            flags |= {a.value for a in node.args if isinstance(a, ast.Constant) and isinstance(a.value, str)}
        if node.func.attr == "parser" and getattr(node.func.value, "id", "") == "harness":
            flags |= {f"--{k.arg}" for k in node.keywords
                      if k.arg in ("out", "device", "precision", "quick", "replot")
                      and not (isinstance(k.value, ast.Constant) and k.value.value is None)}
    return flags


_HELP = {}


def flags_of(kind: str, name: str):
    """The flags ``kind`` ("scene", "file", "benchmark") ``name`` takes (a set) or its help text (a str)."""
    key = (kind, name)
    if key not in _HELP:
        _HELP[key] = {"scene": scene_flags, "file": file_flags, "benchmark": benchmark_flags}[kind](name)
    return _HELP[key]


def has_flag(flags, flag: str) -> bool:
    if isinstance(flags, set):
        return flag in flags
    return re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", flags) is not None


# ---------------------------------------------------------------------------------------------------- checks

def problems(command: str) -> list:
    """What would fail if ``command`` were pasted (an empty list: nothing)."""
    bad = [f"shell operator {op!r} outside quotes" for op in operators(command)]
    w = words(command)
    if not w:
        return bad + ["no program"]
    prog, args = w[0], w[1:]
    if prog in ("export", "echo"):
        return bad
    if prog == "timeout":  # coreutils: timeout [-s SIGNAL] [--preserve-status] DURATION COMMAND
        rest = list(args)
        while rest and rest[0].startswith("-"):
            rest = rest[2:] if rest[0] in ("-s", "-k") else rest[1:]
        return bad + (problems(shlex.join(rest[1:])) if len(rest) > 1 else ["timeout: DURATION COMMAND"])
    if prog not in PROGRAMS + SHELL:
        return bad + [f"{prog!r} is not found in a fresh shell: name it {', '.join(PROGRAMS)}"]
    if prog == ".venv/bin/mpiexec":
        if len(args) < 3 or args[0] != "-n" or not args[1].isdigit():
            return bad + ["mpiexec: -n RANKS, then the command"]
        return bad + problems(shlex.join(args[2:]))
    if prog == ".venv/bin/pip":
        return bad
    if prog == ".venv/bin/warp-acoustics":
        return bad + _command_problems(args)
    return bad + _python_problems(args)


def _placeholders(args):
    return [f"placeholder {a!r}: write a value" for a in args if PLACEHOLDER.match(a) and not a.startswith("-")]


def _flag_problems(flags, args, what):
    out = []
    for a in args:
        if a.startswith("--"):
            flag = a.split("=", 1)[0]
            if not has_flag(flags, flag):
                out.append(f"{what} has no flag {flag}")
    return out + _placeholders(args)


def _command_problems(args):
    if not args:
        return []  # the usage
    cmd, rest = args[0], args[1:]
    if cmd in ("scenes", "info"):
        return [f"warp-acoustics {cmd} takes no arguments"] if rest else []
    if cmd != "run" or not rest:
        return [f"warp-acoustics: unknown command {' '.join(args)!r}"]
    target, rest = rest[0], rest[1:]
    if target in ("-h", "--help"):
        return ["warp-acoustics run --help takes nothing after it"] if rest else []
    if target.endswith(".toml"):
        path = ROOT / target if (ROOT / target).is_file() else DOC_FILES.get(target)
        if path is None:
            return [f"no scene file {target} (in the repository, or a ```toml block of the docs naming it)"]
        bad = _flag_problems(flags_of("file", str(path)), rest, f"warp-acoustics run {target}")
        if bad:
            return bad
        from warp_acoustics import command

        return _setup_problems(lambda: command.run_file(str(path), list(rest), setup_only=True),
                               f"warp-acoustics run {target}")
    return _module_problems(f"scenarios.{target}", rest)


def _setup_problems(call, what):
    """Parse the flags and build the scene and its configuration as the run would, run nothing
    (``setup_only``): a bad value, a refused combination or a check up front fails here."""
    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            result = call()
    except SystemExit as e:
        return [] if e.code in (0, None) else [f"{what}: exit {e.code}: {err.getvalue().strip()[-300:]}"]
    except Exception as e:  # a ConfigError of the set-up, or worse
        return [f"{what}: {type(e).__name__}: {e}"]
    if isinstance(result, int) and result != 0:
        return [f"{what}: exit {result}: {err.getvalue().strip()[-300:]}"]
    return []


def _python_problems(args):
    if args[:1] == ["-c"] and len(args) >= 2:
        return _code_problems(args[1])
    if args and args[0].endswith(".py"):
        return [] if (ROOT / args[0]).is_file() else [f"no script {args[0]}"]
    if args[:1] != ["-m"] or len(args) < 2:
        return [f"python: -m MODULE or -c CODE, got {' '.join(args[:2])!r}"]
    return _module_problems(args[1], args[2:])


def _module_problems(module, rest):
    if module == "warp_acoustics.command":
        return _command_problems(rest)
    if module == "pytest":
        return [f"no test file {a}" for a in rest if a.startswith("tests/") and not (ROOT / a.split("::")[0]).exists()]
    for kind, package in (("scene", "scenarios"), ("benchmark", "benchmarks")):
        if module.startswith(package + "."):
            name = module[len(package) + 1:]
            if not (ROOT / package / f"{name}.py").is_file():
                return [f"no module {module} ({package}/{name}.py)"]
            bad = _flag_problems(flags_of(kind, name), rest, f"-m {module}")
            if bad or kind != "scene":
                return bad
            return _setup_problems(lambda: importlib.import_module(module).main(list(rest), setup_only=True),
                                   f"-m {module}")
    if importlib.util.find_spec(module) is None:
        return [f"no module {module}"]
    return []


def _code_problems(code):
    try:
        tree = ast.parse(code)
    except SyntaxError as e:
        return [f"-c: {e}"]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [f"-c: no module {a.name}" for a in node.names if importlib.util.find_spec(a.name) is None]
        elif isinstance(node, ast.ImportFrom) and node.module:
            try:
                mod = importlib.import_module(node.module)
            except ImportError:
                out.append(f"-c: no module {node.module}")
                continue
            for a in node.names:
                if not hasattr(mod, a.name) and importlib.util.find_spec(f"{node.module}.{a.name}") is None:
                    out.append(f"-c: {node.module} has no {a.name}")
    return out


# ---------------------------------------------------------------------------------------------------- tests

@pytest.fixture(scope="module", autouse=True)
def _doc_files(tmp_path_factory):
    DOC_FILES.update(doc_files(tmp_path_factory.mktemp("doc_files")))
    yield
    DOC_FILES.clear()


def test_the_docs_hold_commands():
    """The extraction finds the commands it must (a broken extraction would pass every test below)."""
    cmds = [c for _, c in COMMANDS]
    assert len(CONCRETE) > 50
    assert ".venv/bin/python -m scenarios.one_way --out results/one_way" in cmds
    assert any(c.startswith(".venv/bin/mpiexec -n 2") for c in cmds)
    assert all(r in cmds for r in RUN), [r for r in RUN if r not in cmds]


@pytest.mark.parametrize("item", COMMANDS, ids=[_id(c) for c in COMMANDS])
def test_every_command_names_a_program_a_fresh_shell_finds(item):
    where, command = item
    if command.startswith(SETUP):
        return
    prog = words(command)[0] if words(command) else ""
    assert prog in PROGRAMS + SHELL, f"{where}: `{command}`: {prog!r} is not found in a fresh shell"


@pytest.mark.parametrize("item", CONCRETE, ids=[_id(c) for c in CONCRETE])
def test_every_command_is_pasteable(item):
    where, command = item
    assert problems(command) == [], f"{where}: `{command}`"


def test_the_check_finds_what_fails_when_pasted():
    """The failures issue 25 saw, each caught (the check is not one that passes everything)."""
    assert problems("python -m scenarios.interface --out results/interface")
    assert any("operator" in p for p in problems(".venv/bin/python -m scenarios.tube_reflection --end rigid|release"))
    assert problems("warp-acoustics run examples/one_way.toml --resume results/x")
    assert problems(".venv/bin/python -m scenarios.one_way --frobnicate 1")
    assert problems(".venv/bin/python -m scenarios.absorbing_layer --ppw N")
    assert problems(".venv/bin/python -m benchmarks.accuracy_sweep --no-such-flag")
    assert problems(".venv/bin/python -m benchmarks.no_such_benchmark")
    assert problems(".venv/bin/python -c \"from warp_acoustics.physics import no_such_module\"")
    assert problems(".venv/bin/python -m scenarios.one_way --end rigid")  # not one of its choices
    assert problems(".venv/bin/python -m scenarios.one_way --t-end -1")  # refused by the set-up
    assert problems(".venv/bin/python -m scenarios.one_way --out results/x") == []


def test_the_programs_are_in_the_environment():
    """The programs the docs name lie beside this interpreter (.venv/bin/ after the README's set-up)."""
    bindir = Path(sys.executable).parent
    named = {words(c)[0] for _, c in COMMANDS if words(c) and words(c)[0].startswith(".venv/bin/")}
    missing = [p for p in sorted(named) if not (bindir / Path(p).name).exists()]
    assert missing == [], f"not in {bindir}: {missing}"


def test_every_long_command_is_listed():
    """Each concrete command not run here is in tests/data/docs_commands.json, with its time or why not."""
    listed = {r["command"] for r in json.loads(TIMES.read_text())["commands"]}
    unlisted = sorted({c for _, c in CONCRETE if c not in RUN and c not in listed})
    assert unlisted == [], "add to tests/data/docs_commands.json:\n" + "\n".join(unlisted)


def test_every_listed_command_is_still_in_the_docs():
    """A listed command no page gives any more is a stale entry: its time describes nothing."""
    listed = [r["command"] for r in json.loads(TIMES.read_text())["commands"]]
    given = {c for _, c in CONCRETE}
    stale = sorted(c for c in listed if c not in given)
    assert stale == [], "no page gives these; drop them from tests/data/docs_commands.json:\n" + "\n".join(stale)


@pytest.mark.parametrize("command", RUN)
def test_the_short_commands_run(command, tmp_path):
    """Run in a temporary folder with the repository importable, as pasted (the interpreter: this one)."""
    w = words(command)
    exe = [sys.executable] if w[0] == ".venv/bin/python" else [sys.executable, "-m", "warp_acoustics.command"]
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run(exe + w[1:], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip()


def test_a_scene_files_run_names_itself_as_a_shell_types_it():
    """The usage (and so the resume hint after an interruption) of a scene file's run starts with a program
    a fresh shell finds: the warp-acoustics script beside the interpreter, or the interpreter itself."""
    from warp_acoustics import command

    usage = file_flags(str(ROOT / "examples" / "one_way.toml"))
    first = usage.split("usage:", 1)[1].split()[0]
    assert Path(first).is_file() and os.access(first, os.X_OK), usage[:200]
    assert shlex.split(command.program())[0] == first
