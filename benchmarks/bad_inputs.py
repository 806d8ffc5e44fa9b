"""Every kind of bad input a user can pass, and the one-line error each produces: the table of docs/stability.md.

The cases are tests/bad_input_cases.py's (``tests/test_inputs.py`` runs them all);
this script prints them with their real messages:

    python -m benchmarks.bad_inputs                           # print the table
    python -m benchmarks.bad_inputs --update docs/stability.md  # rewrite it between the markers
"""

from __future__ import annotations

import importlib.util
import re
import sys
import tempfile
from pathlib import Path

from benchmarks import harness

NAME = "bad_inputs"
BEGIN, END = "<!-- bad-inputs -->", "<!-- /bad-inputs -->"
CASES_FILE = Path(__file__).resolve().parents[1] / "tests" / "bad_input_cases.py"
TEMP = re.compile(re.escape(tempfile.gettempdir()) + r"/[^/'\s]+")


def _table():
    """tests/bad_input_cases.py, loaded from its file (tests/ is no package)."""
    spec = importlib.util.spec_from_file_location("bad_input_cases", CASES_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def markdown() -> str:
    table = _table()
    rows = ["| where | bad input | result | message |", "|---|---|---|---|"]
    for case in table.cases():
        kind, msg = table.outcome(case)
        msg = msg.replace("|", "\\|").replace("\n", " ⏎ ")
        msg = TEMP.sub("TMP", msg)  # the cases' temporary folders: one spelling, so the table is the same each run
        rows.append(f"| {case[0]} | `{case[1]}` | {kind} | {msg} |")
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--update", metavar="MARKDOWN", help=f"replace the text between {BEGIN} and {END} in this file")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    table = markdown()
    if not args.update:
        print(table)
        return 0
    with open(args.update) as f:
        text = f.read()
    a, b = text.index(BEGIN) + len(BEGIN), text.index(END)
    harness.write_text(args.update, text[:a] + "\n" + table + "\n" + text[b:])
    print(f"updated {args.update}: {table.count(chr(10)) - 1} bad inputs")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
