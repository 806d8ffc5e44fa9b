"""Measuring runs: error measures against exact fields, convergence slopes, the resolution a method
needs, and the CFL at which runs blow up."""
