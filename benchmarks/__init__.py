"""Benchmark and study scripts: they write data files and charts; tests stay fast."""
