"""Benchmark and study scripts, run from the repository root: they write data files and charts (harness.py).

Not installed with the package, and never imported by the library or the tests.
"""
