"""The README is a landing page, and its "Simulate your own room" section leads to a run.

tests/test_docs_commands.py checks that the section's command parses and that its scene file builds
(``setup_only``); a run also refuses, before it steps, what the checks of ``domain.prepare`` refuse
(a source the spacing does not resolve, a set-up that does not fit in memory). Here the README's own
scene file, as a reader saves it, passes those too, with nothing forced.
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
from pathlib import Path

from warp_acoustics import command
from warp_acoustics.model import domain

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def readme_room() -> tuple:
    """(the TOML text of the README's own-room block, its file name, the commands the README runs it with)."""
    text = README.read_text(encoding="utf-8")
    blocks = re.findall(r"^```toml\n(.*?)^```", text, re.S | re.M)
    assert len(blocks) == 1, "the README holds one scene file (its own-room section)"
    name = re.search(r'^name\s*=\s*"([^"]+)"', blocks[0], re.M).group(1)
    runs = [line.strip() for line in text.splitlines()
            if line.strip().startswith(f".venv/bin/warp-acoustics run {name}.toml")]
    assert runs, f"the README runs {name}.toml"
    return blocks[0], f"{name}.toml", runs


def test_the_readme_is_a_landing_page():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 150, f"README.md has {len(lines)} lines: the measurements belong in docs/"
    assert "<!-- test-command -->" in lines and "<!-- /test-command -->" in lines


def test_the_readme_room_passes_the_checks_before_a_run(tmp_path):
    toml, filename, runs = readme_room()
    path = tmp_path / filename
    path.write_text(toml, encoding="utf-8")
    for run in runs:
        argv = shlex.split(run)[3:]  # after ".venv/bin/warp-acoustics run FILE"
        assert "--allow-under-resolved" not in argv
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            scene, config = command.run_file(str(path), argv, setup_only=True)
            forced = domain.prepare(scene, config)
        assert forced == [], run
        assert len(scene.sources) >= 1 and len(scene.probes) >= 1
