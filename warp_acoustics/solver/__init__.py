"""The one solver for d = 1, 2, 3: Simulation (simulation.py: the set-up and the orchestration of a
run) and its parts — the particle set-up (particle_setup.py), the device state (state_arrays.py),
the leapfrog step and its graph (stepper.py) with the walls' and layers' share (boundary_step.py)
and the probes' record (probe_recorder.py), the step kernels (step_kernels.py), the boundaries'
and zones' kernels (boundary_kernels.py, zone_kernels.py), the run loop (run_loop.py), the energy
guard (guard.py), state in and out (run_state.py) — and the plain-NumPy reference scheme the
tests measure it against (reference.py)."""
