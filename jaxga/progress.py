"""A progress line for long runs: generations done, runs, elapsed time and ETA.

It is a callback for :func:`jaxga.solve` (called between chunks of generations), so it never
touches the compiled program, its batching or its results.
"""

from __future__ import annotations

import sys
import time
from typing import NamedTuple, TextIO


class Progress(NamedTuple):
    """What :func:`jaxga.solve` tells its ``progress`` callback after each chunk of
    generations (host values, never traced)."""

    stage: int          # GA stage, 1 for the first; later ones are fleet-descent stages
    generation: int     # generations done in this stage
    generations: int    # generations this stage runs at most
    best_cost: float    # least penalised cost of any run of the batch so far, yuan
    runs: int           # runs in the batch
    elapsed_s: float    # wall seconds since the call began (compilation included)


class ProgressLine:
    """Rewrites one terminal line on ``stream`` after each chunk, and ends it when done.

    Args:
        runs: runs in the batch, for the display.
        label: what is running, e.g. ``"solve factory20"``.
        stream: where to write (default stderr).
    """

    def __init__(self, runs: int, label: str = "", stream: TextIO | None = None):
        self.runs = runs
        self.label = label
        self.stream = stream or sys.stderr
        self.started = time.perf_counter()
        self.stage = 1
        self.last = 0

    def __call__(self, update: Progress) -> None:
        done, total = update.generation, update.generations
        if update.stage != self.stage:  # the next GA stage of a fleet descent began
            self.stage = update.stage
            self.started = time.perf_counter()
        elapsed = time.perf_counter() - self.started
        eta = elapsed / done * (total - done) if done else float("nan")
        width = 24
        filled = int(width * done / max(total, 1))
        bar = "#" * filled + "." * (width - filled)
        stage = f" (descent stage {self.stage})" if self.stage > 1 else ""
        text = (f"\r{self.label}{stage} [{bar}] generation {done}/{total}, {self.runs} run(s), "
                f"{elapsed:.1f} s elapsed, ETA {eta:.1f} s ")
        self.stream.write(text)
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()

    def close(self) -> None:
        """End the line (after an early stop)."""
        self.stream.write("\n")
        self.stream.flush()


def wanted(quiet: bool, stream: TextIO | None = None) -> bool:
    """Whether to show progress: not asked to be quiet, and writing to a terminal."""
    stream = stream or sys.stderr
    return not quiet and hasattr(stream, "isatty") and stream.isatty()
