"""What a run says while it runs, and how it stops on request.

* :func:`say`: one line for the ``warp_acoustics`` logger (silent unless the
  application configures logging) and, when the run was asked for progress,
  on stdout (warnings on stderr).
* :func:`slow_note`: a note on stdout if a block (kernel compilation) takes
  longer than a second; nothing if it is quick.
* :class:`Progress`: a tqdm bar with rate and ETA when stderr is a terminal
  (shown only for runs that last more than a couple of seconds), plain lines
  otherwise: at most about ten, no more often than every five seconds.
* :func:`stop_on_signals`: SIGINT and SIGTERM set a flag that the run loop reads
  at its next check, instead of raising wherever the signal lands; a second
  signal acts at once.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
import threading
import time
from typing import Optional

log = logging.getLogger("warp_acoustics")

#: time.perf_counter() when this package was first imported (the process's start, its imports included, as
#: far as this package can see it); a command's clock starts here (:func:`begin_command`)
IMPORTED_AT = time.perf_counter()
_command_started: Optional[float] = None


def begin_command() -> None:
    """Mark this process as one command-line run: :func:`command_elapsed_s` counts from the package's import."""
    global _command_started
    _command_started = IMPORTED_AT


def command_elapsed_s() -> Optional[float]:
    """Seconds since the command-line run began (its imports included); None outside one (a library call)."""
    return None if _command_started is None else time.perf_counter() - _command_started


def say(enabled: bool, message: str, level: int = logging.INFO) -> None:
    """Log ``message``; also print it if ``enabled``: warnings to stderr, the rest to stdout."""
    log.log(level, message)
    if enabled:
        print(message, file=sys.stderr if level >= logging.WARNING else sys.stdout, flush=True)


def format_seconds(s: float) -> str:
    """A duration for people: 0.06 s, 14 s, 3.2 min, 1.5 h."""
    if s < 1.0:
        return f"{s:.2g} s"
    if s < 120.0:
        return f"{s:.0f} s"
    if s < 7200.0:
        return f"{s / 60:.1f} min"
    return f"{s / 3600:.1f} h"


@contextlib.contextmanager
def slow_note(enabled: bool, message: str, after_s: float = 1.0):
    """Print ``message`` to stdout if the block is still running after ``after_s`` seconds.

    Yields a list that holds True once the message was shown.
    """
    shown = []
    if not enabled:
        yield shown
        return

    def note():
        shown.append(True)
        print(message, flush=True)

    timer = threading.Timer(after_s, note)
    timer.daemon = True
    timer.start()
    try:
        yield shown
    finally:
        timer.cancel()


#: the least time between two plain progress lines, s (read when a Progress is made)
PLAIN_INTERVAL_S = 5.0


class Progress:
    """Progress of ``total`` steps from ``initial``; ``update(done)`` at each check, ``close()`` at the end.

    ``min_interval_s``: the least time between plain lines (None: :data:`PLAIN_INTERVAL_S`).
    """

    def __init__(self, enabled: bool, total: int, initial: int = 0, dt: float = 0.0,
                 min_interval_s: Optional[float] = None):
        self.enabled, self.total, self.dt = enabled, total, dt
        self.t0 = time.perf_counter()
        self.start, self.last_done, self.last_t = initial, initial, self.t0
        self.min_interval_s = PLAIN_INTERVAL_S if min_interval_s is None else min_interval_s
        self.bar = None
        if enabled and _is_terminal(sys.stderr):
            from tqdm import tqdm

            try:
                sized = os.get_terminal_size(sys.stderr.fileno()).columns > 0
            except (OSError, ValueError, AttributeError):
                sized = False
            # a terminal that reports no width would get an empty bar: give it 80 columns
            self.bar = tqdm(total=total, initial=initial, unit="step", file=sys.stderr, delay=2.0,
                            dynamic_ncols=sized, ncols=None if sized else 80, leave=False, smoothing=0.1)

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.update(done - self.bar.n)
            return
        now = time.perf_counter()
        if (now - self.last_t >= self.min_interval_s and done - self.last_done >= self.total / 10
                and done < self.total):
            rate = (done - self.start) / max(now - self.t0, 1e-12)
            print(f"  step {done}/{self.total} ({100.0 * done / self.total:.0f}%), t = {done * self.dt:.4g} s, "
                  f"{rate:.3g} steps/s, eta {format_seconds((self.total - done) / rate)}",
                  file=sys.stderr, flush=True)
            self.last_done, self.last_t = done, now

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _is_terminal(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class StopRequest:
    """Set by :func:`stop_on_signals`: ``reason`` is the signal's name once one arrived."""

    def __init__(self):
        self.reason = None


@contextlib.contextmanager
def stop_on_signals(request: StopRequest, signals=(signal.SIGINT, signal.SIGTERM)):
    """While inside, SIGINT/SIGTERM set ``request.reason`` (the loop stops at its next check).

    The first signal puts the previous handler back, so a second one acts at
    once (KeyboardInterrupt for SIGINT). Outside the main thread signals cannot
    be caught: the block then runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield request
        return
    old = {}

    def handler(signum, frame):
        request.reason = signal.Signals(signum).name
        signal.signal(signum, old[signum])

    for s in signals:
        prev = signal.getsignal(s)
        old[s] = prev if prev is not None else signal.SIG_DFL
        signal.signal(s, handler)
    try:
        yield request
    finally:
        for s, h in old.items():
            signal.signal(s, h)
