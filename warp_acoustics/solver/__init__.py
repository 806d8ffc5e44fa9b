"""The one solver for d = 1, 2, 3: Simulation (simulation.py) and its parts — the particle set-up,
the step kernels, the boundaries' and zones' kernels, the run loop, the energy guard, state in and
out — and the plain-NumPy reference scheme the tests measure it against."""
