"""Make the repository root importable (warp_acoustics, scenarios) when pytest runs from a checkout."""

import sys
from pathlib import Path

import warp as wp

ROOT = str(Path(__file__).resolve().parents[1])
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

wp.config.quiet = True  # no start-up banner in test output
