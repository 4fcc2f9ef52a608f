"""Progress lines of both back ends: per load step and per time step the fraction done, the elapsed time and
an estimate of the time left; notes (a cut-back, a form being compiled, what was rebuilt) between them.

Levels (``ancf-plate run --progress``, ``Simulation(progress=...)``):

    "newton"  every Newton iteration, and a plain line per step
    "steps"   one line per step: on a terminal one line updated in place (at most TTY_RATE times a second);
              in a log (not a terminal) and under MPI plain lines, the first and last step and in between at
              most one a LOG_INTERVAL seconds or per tenth of the way
    "none"    nothing

True is "steps", False (and None) "none".  Only rank 0 writes; the other ranks' reporter is silent.  The estimate
of the time left is linear in the fraction done, t_left = t_elapsed (1 - f) / f: load factor lam = f in statics,
t / end_time in dynamics (fixed steps cost about the same; adaptive load steps grow, so it is pessimistic there).
"""

from __future__ import annotations

import sys
import time

from formulation.physics.scene import SceneError

LEVELS = ("newton", "steps", "none")
#: plain lines (logs, MPI): at most one per LOG_INTERVAL seconds, besides one per tenth of the way
LOG_INTERVAL = 10.0
LOG_FRACTION = 0.1
#: a terminal's updating line is redrawn at most this often (s)
TTY_RATE = 0.1
_CLEAR = "\r\x1b[K"  # carriage return, erase to the end of the line


def progress_level(progress):
    """The level of a ``progress`` value: True / False / None or one of LEVELS (a SceneError names others)."""
    if progress is True:
        return "steps"
    if progress is False or progress is None:
        return "none"
    if isinstance(progress, str) and progress in LEVELS:
        return progress
    raise SceneError(f"progress: {progress!r} is not one of {', '.join(LEVELS)} (or True = steps, False = none)")


def clock(seconds):
    """A duration for people: '4.2 s', '3 min 05 s', '2 h 07 min'."""
    if not seconds == seconds or seconds == float("inf"):
        return "?"
    s = max(0.0, float(seconds))
    if s < 60:
        return f"{s:.1f} s" if s < 10 else f"{s:.0f} s"
    if s < 3600:
        return f"{int(s // 60)} min {int(s % 60):02d} s"
    return f"{int(s // 3600)} h {int(s % 3600 // 60):02d} min"


class Progress:
    """A reporter: :meth:`note` lines, the Newton loops' :attr:`newton_log`, and :meth:`task` for a counted run."""

    def __init__(self, level="steps", stream=None, rank=0, plain=None, now=time.monotonic):
        self.level = progress_level(level) if rank == 0 else "none"
        self.stream = stream if stream is not None else sys.stderr
        tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.live = self.level == "steps" and tty and not plain  # one updating line
        self.now, self.line = now, ""  # the updating line shown now ("" none)

    @property
    def quiet(self):
        return self.level == "none"

    @property
    def newton_log(self):
        """The Newton loops' per-iteration logger (None below the "newton" level)."""
        return self.note if self.level == "newton" else None

    def _write(self, text):
        self.stream.write(text)
        self.stream.flush()

    def note(self, text):
        """A line of its own (above a terminal's updating line, which is drawn again below it)."""
        if self.quiet:
            return
        if self.line:
            self._write(f"{_CLEAR}{text}\n{self.line}")
        else:
            self._write(f"{text}\n")

    def show(self, text, final=False):
        """A task's progress line: updated in place on a terminal, else a plain line."""
        if self.quiet:
            return
        if self.live:
            self.line = "" if final else text
            self._write(f"{_CLEAR}{text}" + ("\n" if final else ""))
        else:
            self._write(f"{text}\n")

    def task(self, what, total=1.0, unit=""):
        """A :class:`Task` that reports progress from 0 to ``total`` (in ``unit``)."""
        return Task(self, what, total, unit)


class Task:
    """One counted run (a load-stepped solve, a time integration, frames of an animation)."""

    def __init__(self, progress, what, total, unit):
        self.progress, self.what, self.total, self.unit = progress, what, float(total), unit
        self.start = progress.now()
        self.last_time, self.last_fraction = None, 0.0

    def eta(self, fraction):
        """(elapsed, estimated time left) at ``fraction`` done."""
        elapsed = self.progress.now() - self.start
        return elapsed, (elapsed * (1.0 - fraction) / fraction if fraction > 0 else float("inf"))

    def line(self, done, detail=""):
        """The progress line at ``done`` (of total)."""
        fraction = min(max(done / self.total, 0.0), 1.0) if self.total > 0 else 1.0
        elapsed, left = self.eta(fraction)
        head = f"{self.what}{detail}"
        return fraction, f"{head}  {100 * fraction:5.1f} %  elapsed {clock(elapsed)}, ETA {clock(left)}"

    def _due(self, fraction, final):
        """Whether a plain line (or a terminal redraw) is due now."""
        p = self.progress
        if final or self.last_time is None or p.level == "newton":
            return True
        wait = TTY_RATE if p.live else LOG_INTERVAL
        return p.now() - self.last_time >= wait or (not p.live and fraction - self.last_fraction >= LOG_FRACTION - 1e-12)

    def update(self, done, detail="", final=False):
        """Report ``done`` (of total); ``detail`` follows the task's name.  ``final``: the last line."""
        if self.progress.quiet:
            return
        fraction, text = self.line(done, detail)
        if self._due(fraction, final):
            self.last_time, self.last_fraction = self.progress.now(), fraction
            self.progress.show(text, final)

    def close(self):
        """End a terminal's updating line (after a failure: the line stays as it was)."""
        if self.progress.line:
            self.progress.show(self.progress.line, final=True)


def reporter(progress, rank=0, size=1, stream=None):
    """A :class:`Progress` from a ``progress`` value (True / False / a level), or ``progress`` itself when it is
    one; under MPI (size > 1) plain lines, rank 0 only."""
    if isinstance(progress, Progress):
        return progress
    return Progress(progress, stream, rank=rank, plain=size > 1)
