"""The run loop both solvers share: steps in chunks between checks, and what happens at a check.

:class:`Simulation.run` (1D, solver/simulation.py) and :class:`Simulation.run` (2D/3D,
solver/simulation.py) each hand this loop their :class:`Parts` — how to start, step,
capture a graph, measure the energy, bound it, keep and restore the last good
state, take a snapshot and (1D) a checkpoint — and the loop owns the rest:

* the schedule (:func:`chunk_schedule`): a check every ``interval`` steps (even,
  so the two δρ buffers are back in place after a chunk; about 50 checks per run
  unless ``check_interval`` says otherwise), and the graph's chunk of steps;
* the warm-up (:meth:`RunLoop.warm_up`): the state at t = 0, the graph captured
  (``wp.ScopedCapture``, CPU and CUDA) and replayed once untimed — a new graph's
  first replay is slow — and the state at t = 0 again; its time gives the start
  line's estimate and goes to ``compile_time_s``, with a note if it is slow
  (kernels compiled on first use);
* at every check, in this order: the energy guard (non-finite values, or the
  energy over ``energy_growth_limit`` times what the initial state and the sources
  could supply, which each solver bounds in its own way: 1D e0 + the zones' power
  × t, 2D/3D e0 + the work the point sources did) raising
  :class:`SimulationDiverged` with the last state that passed; the passing state
  kept on the device (guard.KeptState); ``on_check(done, n_steps)``; the progress
  bar; a stop request (SIGINT/SIGTERM, progress.stop_on_signals) raising
  :class:`SimulationInterrupted` with the state there; checkpoints every so many
  steps or seconds;
* what the run says (io/progress.py): the start line — N, neighbours, dt, steps,
  device, the estimate — and the progress bar or plain lines, only when asked for.

A resumed run (``resume`` in :class:`Parts`) replays exactly the steps and graph
chunks the uninterrupted run would have, so its result is bit-identical.

On several MPI ranks (parallel/distributed.py, parallel/ranks.py) the same loop runs on every
rank, and the collectives are parts of it: ``reduce`` sums the energies and ORs the
non-finite count, the stop requests and rank 0's checkpoint clock over the ranks (one
collective per check), so that every rank takes the same decision at the same step;
``stop_reason`` agrees on the reason a stop was requested; ``barrier`` brackets the
warm-up's timing; the snapshots and checkpoints the loop takes are the solver's whole-set
gathers. A solver whose steps cannot be one Warp graph (the ranks exchange halos between
the halves) hands ``capture`` a callable that replays the chunk instead: the schedule is
then the single process's, graph chunks included.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass
from typing import Callable, Optional

import warp as wp

from warp_acoustics.io import progress as report
from warp_acoustics import validation
from warp_acoustics.errors import ConfigError, SimulationDiverged, SimulationInterrupted

#: a note shown when a run's set-up (neighbours, kernel compilation) takes more than a second
COMPILE_NOTE = "  setting up: neighbour search and Warp kernels (compiled on first use, then cached) ..."


def check_run_arguments(t_end, on_check, checkpoint_every, checkpoint_seconds, on_checkpoint) -> tuple:
    """The arguments every solver's ``run`` shares, checked: (t_end, checkpoint_every, checkpoint_seconds).

    ConfigError naming the argument for a non-positive t_end, a negative or non-integer
    checkpoint_every, a negative checkpoint_seconds, or a callback that is not callable.
    """
    t_end = validation.positive("t_end", t_end)
    for name, f in (("on_check", on_check), ("on_checkpoint", on_checkpoint)):
        if f is not None and not callable(f):
            raise ConfigError(name, f"must be callable or None, got {f!r}")
    return (t_end, validation.integer("checkpoint_every", checkpoint_every, 0),
            validation.non_negative("checkpoint_seconds", checkpoint_seconds))


def chunk_schedule(n_steps: int, check_interval: int = 0) -> tuple:
    """(interval, chunk_steps): steps between checks (``check_interval``, 0: about 50 checks per run;
    made even) and the steps one graph replays (the interval, or the whole run if shorter; even)."""
    interval = check_interval or max(2, n_steps // 50)
    interval += interval % 2  # even: the δρ buffers are back in place after a chunk
    chunk_steps = min(interval, n_steps)
    chunk_steps -= chunk_steps % 2
    return interval, chunk_steps


@dataclass
class Parts:
    """What the loop asks of a solver, as callables (the time step is theirs to close over).

    Attributes:
        start: put the state at t = 0 (and the probes' step 0).
        step: one step, launch by launch (the warm-up without a graph).
        steps: ``steps(first, count)``: steps first+1 .. first+count, launch by launch.
        capture: ``capture(count)`` -> a graph of ``count`` steps (None: the solver has none).
        energy: () -> (acoustic energy, number of non-finite values).
        supplied: ``supplied(done, e0)`` -> the energy the initial state and the sources
            could have supplied after ``done`` steps.
        excess: ``excess(energy, supplied, bound)`` -> the divergence message's reason
            when the energy exceeds ``bound`` = limit × supplied.
        keep_good, good_snapshot, snapshot: keep the current state as the last that
            passed the guard; that kept state made current, as a snapshot; the current
            state as a snapshot.
        start_line: ``start_line(done, per_step_s)`` -> the line said before stepping.
        resume: () -> (step, e0) after putting a checkpoint on the device (None: from t = 0).
        checkpoint: () -> the state to resume from (None: the solver has none; then an
            interrupted run carries no ``state``).
        reduce: ``reduce((energy, bad), stop, due)`` -> (energy, bad, stop, due) over every
            rank (None: one process, the values as they are).
        stop_reason: ``stop_reason(reason or None)`` -> the reason some rank was asked to
            stop (None: one process).
        barrier: () -> every rank there (None: one process).
        lead: whether this process's wall clock decides ``checkpoint_seconds`` (rank 0).
        timed: () called as the timed span of stepping begins (to zero counters).
        stopped: () called as it ends: at the end, a divergence or a stop (every rank alike).
    """

    start: Callable[[], None]
    step: Callable[[], None]
    steps: Callable[[int, int], None]
    energy: Callable[[], tuple]
    supplied: Callable[[int, float], float]
    excess: Callable[[float, float, float], str]
    keep_good: Callable[[], None]
    good_snapshot: Callable[[], object]
    snapshot: Callable[[], object]
    start_line: Callable[[int, float], str]
    capture: Optional[Callable[[int], object]] = None
    resume: Optional[Callable[[], tuple]] = None
    checkpoint: Optional[Callable[[], dict]] = None
    reduce: Optional[Callable[[tuple, bool, bool], tuple]] = None
    stop_reason: Optional[Callable[[Optional[str]], str]] = None
    barrier: Optional[Callable[[], None]] = None
    lead: bool = True
    timed: Optional[Callable[[], None]] = None
    stopped: Optional[Callable[[], None]] = None


class RunLoop:
    """One run of ``n_steps`` steps of ``dt`` through a solver's :class:`Parts` (see the module docstring).

    After :meth:`run` (or its exception) the loop holds ``compile_time_s`` (warm-up:
    compilation, capture, the graph's first replay), ``wall_time_s`` and
    ``cpu_time_s`` (time.process_time over the same span: stepping and checks),
    ``per_step_s`` (the warm-up's estimate) and ``info``: the schedule and the
    guard's reference energy (done, n_steps, dt, interval, chunk_steps, e0), which
    a checkpoint records.
    """

    def __init__(self, parts: Parts, *, dt: float, n_steps: int, interval: int, chunk_steps: int, device,
                 graph: bool, energy_growth_limit: float, progress: bool = False, compile_note: bool = True):
        self.parts, self.device = parts, device
        self.graph_wanted = bool(graph) and parts.capture is not None and chunk_steps >= 2
        self.limit = energy_growth_limit
        self.talk = bool(progress)
        self.compile_note = compile_note
        self.info = {"done": 0, "n_steps": n_steps, "dt": dt, "interval": interval, "chunk_steps": chunk_steps,
                     "e0": None}
        self.compile_time_s = 0.0
        self.wall_time_s = self.cpu_time_s = None
        self.per_step_s = None
        self.graph = None
        self.compile_noted = False

    @property
    def done(self) -> int:
        return self.info["done"]

    def warm_up(self) -> None:
        """The state at t = 0, the graph (or one step) compiled and run once untimed, t = 0 again."""
        p, chunk = self.parts, self.info["chunk_steps"]
        t0 = time.perf_counter()
        barrier = p.barrier if p.barrier is not None else (lambda: None)
        with report.slow_note(self.talk and self.compile_note, COMPILE_NOTE) as shown:
            p.start()
            if self.graph_wanted:
                self.graph = p.capture(chunk)
            if self.graph is not None and not callable(self.graph):
                # The first replay of a new graph is slow (on an H100, runs of one replay
                # measured 17.6 µs per step at N = 1e4 against 6.4 µs once the graph
                # had run): replay it once now, untimed, then start over. Its time
                # gives the start line's estimate (an upper bound).
                t_warm = time.perf_counter()
                wp.capture_launch(self.graph)
                wp.synchronize_device(self.device)
                self.per_step_s = (time.perf_counter() - t_warm) / chunk
            else:
                p.step()  # compiles everything the loop uses
                wp.synchronize_device(self.device)
                barrier()
                t_warm = time.perf_counter()
                p.step()
                wp.synchronize_device(self.device)
                barrier()
                self.per_step_s = time.perf_counter() - t_warm
            p.start()
            wp.synchronize_device(self.device)
        self.compile_time_s = time.perf_counter() - t0
        self.compile_noted = bool(shown)

    def run(self, on_check: Optional[Callable[[int, int], None]] = None, *, checkpoint_every: int = 0,
            checkpoint_seconds: float = 0.0, on_checkpoint: Optional[Callable[[dict], None]] = None,
            handle_signals: bool = True):
        """Warm up, then step to the end with a check every interval; returns the final snapshot.

        Raises :class:`SimulationDiverged` (``partial``: the last state that passed) or, on
        SIGINT/SIGTERM with ``handle_signals`` (main thread only), :class:`SimulationInterrupted`
        at the next check (``partial``: the state there; ``state``: its checkpoint, if the
        solver has one). ``on_checkpoint(state)`` at the first check at least
        ``checkpoint_every`` steps or ``checkpoint_seconds`` of wall-clock time after the last.
        """
        p, info = self.parts, self.info
        n_steps, dt = info["n_steps"], info["dt"]
        interval, chunk = info["interval"], info["chunk_steps"]
        self.warm_up()
        reduce = p.reduce if p.reduce is not None else (lambda values, stop, due: (*values, stop, due))
        if p.resume is not None:
            done, e0 = p.resume()
        else:
            done, e0 = 0, reduce(p.energy(), False, False)[0]
        info.update(done=done, e0=e0)
        p.keep_good()
        last_checkpoint = done
        stop = report.StopRequest()
        signals = report.stop_on_signals(stop) if handle_signals else contextlib.nullcontext(stop)
        bar = None
        t_wall = t_cpu = None
        try:
            with signals:
                report.say(self.talk, p.start_line(done, self.per_step_s))
                bar = report.Progress(self.talk, n_steps, done, dt)
                if p.timed is not None:
                    p.timed()
                t_wall, t_cpu = time.perf_counter(), time.process_time()
                last_checkpoint_t = t_wall
                while done < n_steps:
                    todo = min(chunk if self.graph is not None else interval, n_steps - done)
                    if self.graph is not None and todo == chunk:
                        self.graph() if callable(self.graph) else wp.capture_launch(self.graph)
                    else:
                        p.steps(done, todo)
                    done += todo
                    info["done"] = done
                    due = bool(checkpoint_seconds) and p.lead and (
                        time.perf_counter() - last_checkpoint_t >= checkpoint_seconds)
                    # one collective per check on ranks: energies, non-finite values, stop requests, the clock
                    energy, bad, stopped, due = reduce(p.energy(), stop.reason is not None, due)
                    bad = int(bad)
                    supplied = p.supplied(done, e0)
                    bound = self.limit * supplied + 1e-300
                    if bad or not math.isfinite(energy) or energy > bound:
                        self._stop_clocks(t_wall, t_cpu)
                        what = (f"{bad} non-finite values of δρ or u" if bad or not math.isfinite(energy) else
                                p.excess(energy, supplied, bound))
                        raise SimulationDiverged(done, done * dt, what, partial=p.good_snapshot())
                    if done < n_steps:
                        p.keep_good()
                    if on_check is not None:
                        on_check(done, n_steps)
                    bar.update(done)
                    if p.reduce is None:  # one process: a request or the clock as of now (on_check included)
                        stopped = stop.reason is not None
                        due = bool(checkpoint_seconds) and time.perf_counter() - last_checkpoint_t >= checkpoint_seconds
                    if done < n_steps and stopped:
                        self._stop_clocks(t_wall, t_cpu)
                        reason = p.stop_reason(stop.reason) if p.stop_reason is not None else stop.reason
                        state = p.checkpoint() if p.checkpoint is not None else None
                        raise SimulationInterrupted(done, done * dt, reason, partial=p.snapshot(), state=state)
                    if on_checkpoint is not None and done < n_steps and (
                            (checkpoint_every and done - last_checkpoint >= checkpoint_every) or due):
                        on_checkpoint(p.checkpoint())
                        last_checkpoint, last_checkpoint_t = done, time.perf_counter()
        finally:
            if bar is not None:
                bar.close()
        wp.synchronize_device(self.device)
        self._stop_clocks(t_wall, t_cpu)
        return p.snapshot()

    def _stop_clocks(self, t_wall, t_cpu) -> None:
        self.wall_time_s = time.perf_counter() - t_wall
        # the process's CPU time over the same span: on a CPU device, the core's own work, which
        # other load on a shared machine does not inflate as it does the wall time
        self.cpu_time_s = time.process_time() - t_cpu
        if self.parts.stopped is not None:
            self.parts.stopped()
