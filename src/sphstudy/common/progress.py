"""Where a run is in simulated time, and its progress line on an interactive terminal."""
import sys
import time

# A progress line is drawn only for a run expected to take longer than this (s), once it has run
# for FIRST_DRAW seconds (so its speed is known), and redrawn at most every REDRAW seconds.
LONG_RUN = 3.0
FIRST_DRAW = 1.0
REDRAW = 0.25


class Progress:
    """Follows a run's steps: ``t`` is the simulated time reached (s; 0 before stepping starts), for
    the message of an interrupted run. With a ``stream`` (the CLI passes stderr when it is a
    terminal and the run is not --quiet) it draws one line rewritten in place,
    ``t = 3.2 / 8 s, 12,400 steps/s, ETA 0:00:05``, which ``finish`` (called by ``solver.solve``
    when stepping ends, normally or not) erases."""

    def __init__(self, stream=None):
        self.stream = stream
        self.t = 0.0
        self._drawn = 0

    @classmethod
    def for_terminal(cls, quiet):
        """Drawing on stderr if it is an interactive terminal and the run is not quiet."""
        return cls(sys.stderr if not quiet and sys.stderr.isatty() else None)

    def start(self, dt, steps):
        """Stepping begins: ``steps`` steps of ``dt`` seconds."""
        self.dt, self.steps = dt, steps
        self._started = self._last = time.monotonic()

    def __call__(self, step):
        """``step`` steps are done."""
        self.t = step * self.dt
        if self.stream is None:
            return
        now = time.monotonic()
        elapsed = now - self._started
        rate = step / elapsed if elapsed > 0 else float("inf")
        remaining = (self.steps - step) / rate
        if elapsed < FIRST_DRAW or elapsed + remaining < LONG_RUN or now - self._last < REDRAW:
            return
        self._last = now
        eta = int(remaining + 0.5)
        line = (f"t = {self.t:.3g} / {self.steps * self.dt:g} s, {rate:,.0f} steps/s, "
                f"ETA {eta // 3600}:{eta // 60 % 60:02d}:{eta % 60:02d}")
        self.stream.write("\r" + line.ljust(self._drawn))
        self.stream.flush()
        self._drawn = len(line)

    def finish(self):
        """Erase the progress line, if one was drawn."""
        if self._drawn:
            self.stream.write("\r" + " " * self._drawn + "\r")
            self.stream.flush()
            self._drawn = 0
