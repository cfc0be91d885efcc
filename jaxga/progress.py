"""The progress line of a long command: one terminal line, redrawn in place after each chunk.

A command plans its batched calls as :class:`Task` records (a compare: one per variant; the
paper: every table of both maps) and hands :meth:`ProgressDisplay.task` to the library as
the ``progress`` callback of each call, so the display never touches the compiled program,
its batching or its results. The line fits the terminal's width: fields are shortened, then
dropped, the least needed first (docs/cli.md, "The progress line"). Its ETA covers the GA
stages known ahead, at the rate measured between chunks for each batch size; fleet-descent
stages, whose count no one knows ahead, are marked ``+T/descent``: each takes at most about
T, one GA stage of the current call.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from typing import NamedTuple, TextIO

from tqdm import tqdm

SEPARATOR = " | "
MIN_BAR = 10      # columns below which the bar is left out
FALLBACK_WIDTH = 80


class Progress(NamedTuple):
    """What :func:`jaxga.solve` tells its ``progress`` callback after each chunk of
    generations (host values, never traced)."""

    stage: int          # GA stage, 1 for the first; later ones are fleet-descent stages
    generation: int     # generations done in this stage
    generations: int    # generations this stage runs at most
    best_cost: float    # least penalised cost of any run of the batch so far, yuan
    runs: int           # runs in the batch
    elapsed_s: float    # wall seconds since the call began (compilation included)


class Task(NamedTuple):
    """One batched call a command will make, for the display's plan and ETA."""

    label: str          # what the line shows for it ("hybrid", "Tables 6-9, factory20"); may be ""
    runs: int           # runs in the batch
    generations: int    # generations of its GA stage


class Field(NamedTuple):
    """A part of the line: its full and short text, and how much it is needed (0 most)."""

    text: str
    short: str
    rank: int


def fit(fields: Sequence[Field], width: int) -> str:
    """The fields joined into a line of at most ``width`` columns: short forms replace the
    full ones, then fields are dropped, the least needed (highest rank) first.

    Examples:
        >>> fit([Field("solve f20", "solve f20", 0), Field("best 1.00 yuan", "1.00", 1)], 16)
        'solve f20 | 1.00'
    """
    texts = [f.text for f in fields]
    kept = list(range(len(fields)))

    def line():
        return SEPARATOR.join(texts[i] for i in kept)

    for i in sorted(kept, key=lambda i: -fields[i].rank):
        if len(line()) <= width:
            break
        texts[i] = fields[i].short
    while len(line()) > width and len(kept) > 1:
        kept.remove(max(kept, key=lambda i: fields[i].rank))
    return line()[:width]


def clock(seconds: float) -> str:
    """Seconds as ``m:ss``, or ``h:mm:ss`` from an hour on.

    Examples:
        >>> clock(75.4), clock(3725)
        ('1:15', '1:02:05')
    """
    hours, rest = divmod(round(max(seconds, 0.0)), 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class ProgressDisplay:
    """The progress line of one command: a title, its planned tasks, the current record.

    Args:
        title: the command and scenario, e.g. ``"compare factory20-open"``.
        tasks: the batched calls the command makes, in order.
        descent: whether fleet-descent stages may follow a task's GA stage.
        stream: where to draw (default stderr).
        width: columns of the line (default: the terminal's width less one, read at each
            update so that a resized window is followed).

    Examples:
        >>> import io
        >>> stream = io.StringIO()
        >>> with ProgressDisplay("solve f20", [Task("", 2, 20)], stream=stream, width=60) as d:
        ...     d.task("")(Progress(1, 20, 20, 302.3, 2, 1.0))
        >>> "GA 20/20" in stream.getvalue() and stream.getvalue().endswith("\\n")
        True
    """

    def __init__(self, title: str, tasks: Sequence[Task], *, descent: bool = False,
                 stream: TextIO | None = None, width: int | None = None,
                 clock: Callable[[], float] = time.perf_counter):
        self.title, self.tasks, self.descent = title, list(tasks), descent
        self.stream = stream or sys.stderr
        self.width = width
        self._clock = clock
        self._started = clock()
        self._started_tasks: list[int] = []
        self._last: tuple[int, Progress, float] | None = None  # task index, record, time
        self._best: dict[int, float] = {}
        self._done = 0.0                   # run-generations done
        self._rates: dict[int, list[float]] = {}  # runs -> [run-generations, seconds]
        self._bar = tqdm(total=1.0, file=self.stream, bar_format="{desc}", leave=True,
                         mininterval=0, dynamic_ncols=False, ncols=self._columns())
        self._draw([Field(title, title, 0), Field("starting", "starting", 1)])

    def task(self, label: str = "") -> Callable[[Progress], None]:
        """The ``progress`` callback of the batched call planned as ``label`` (the next
        unstarted task of that label; an unplanned label is shown all the same)."""
        index = next((i for i, t in enumerate(self.tasks)
                      if t.label == label and i not in self._started_tasks), None)
        if index is None:
            self.tasks.append(Task(label, 0, 0))
            index = len(self.tasks) - 1
        self._started_tasks.append(index)
        return lambda record: self.update(index, record)

    def update(self, index: int, record: Progress) -> None:
        """Take the record of task ``index`` and redraw the line."""
        now = self._clock()
        same_stage = (self._last is not None and self._last[0] == index
                      and self._last[1].stage == record.stage)
        before = self._last[1].generation if same_stage else 0
        units = (record.generation - before) * record.runs
        self._done += units
        if same_stage:  # between two chunks of one stage: no compilation, no scoring
            measured = self._rates.setdefault(record.runs, [0.0, 0.0])
            measured[0] += units
            measured[1] += now - self._last[2]
        self._last = (index, record, now)
        self._best[index] = min(self._best.get(index, record.best_cost), record.best_cost)
        self._draw(self._fields(index, record, now))

    def _fields(self, index: int, record: Progress, now: float) -> list[Field]:
        task = self.tasks[index]
        stage = "GA" if record.stage == 1 else f"descent {record.stage}"
        fields = [Field(self.title, self.title, 0)]
        if task.label or len(self.tasks) > 1:
            name = f"{task.label} {index + 1}/{len(self.tasks)}".strip()
            fields.append(Field(name, name, 1))
        generation = f"{stage} {record.generation}/{record.generations}"
        best = self._best[index]
        elapsed = clock(now - self._started)
        fields += [Field(generation, generation, 0),
                   Field(f"best {best:.2f} yuan", f"best {best:.2f}", 2),
                   Field(self._eta(index, record), self._eta(index, record, short=True), 3),
                   Field(f"elapsed {elapsed}", elapsed, 4),
                   Field(f"{record.runs} runs", f"{record.runs} runs", 5)]
        return fields

    def _seconds(self, generations: float, runs: int) -> float:
        """How long ``generations`` of a batch of ``runs`` take at the rate measured for that
        batch size (or, for a size not run yet, the nearest one's rate per run-generation)."""
        rates = self._measured()
        size = runs if runs in rates else min(rates, key=lambda r: abs(r - runs))
        return generations * runs / rates[size]

    def _measured(self) -> dict[int, float]:
        """Run-generations per second by batch size, where measured."""
        return {runs: units / seconds for runs, (units, seconds) in self._rates.items()
                if units > 0 and seconds > 0}

    def _eta(self, index: int, record: Progress, short: bool = False) -> str:
        """The time left for the known GA stages, and what a descent stage may add."""
        if not self._measured():
            return "ETA ?"
        left = self._seconds(record.generations - record.generation, record.runs) + sum(
            self._seconds(t.generations, t.runs) for t in self._later(index))
        text = f"ETA {clock(left)}"
        if not self.descent:
            return text
        per_stage = self._seconds(record.generations, record.runs)
        return text + ("+" if short else f" +{clock(per_stage)}/descent")

    def _later(self, index: int) -> list[Task]:
        """The planned tasks after task ``index`` that have not started."""
        return [t for i, t in enumerate(self.tasks) if i > index and i not in self._started_tasks]

    def _fraction(self, index: int, record: Progress) -> float:
        """The share of the known work (run-generations) done."""
        left = (record.generations - record.generation) * record.runs + sum(
            t.runs * t.generations for t in self._later(index))
        return self._done / (self._done + left) if self._done + left else 1.0

    def _columns(self) -> int:
        if self.width is not None:
            return self.width
        try:
            return os.get_terminal_size(self.stream.fileno()).columns - 1
        except (AttributeError, OSError, ValueError):
            return FALLBACK_WIDTH - 1

    def _draw(self, fields: list[Field]) -> None:
        width = self._columns()
        text = fit(fields, width)
        room = width - len(text) - 3  # " |" before the bar, "|" after it
        self._bar.ncols = width
        if room >= MIN_BAR and self._last is not None:
            self._bar.bar_format = "{desc} |{bar}|"
            self._bar.n = self._fraction(self._last[0], self._last[1])
        else:
            self._bar.bar_format = "{desc}"
        self._bar.set_description_str(text, refresh=False)
        self._bar.refresh()

    def close(self, done: bool = True) -> None:
        """Draw the final line (the total time; ``done`` False: the command stopped) and end
        it, so that what the command prints next starts on a line of its own."""
        if self._bar.disable:
            return
        elapsed = clock(self._clock() - self._started)
        end = f"done in {elapsed}" if done else f"stopped after {elapsed}"
        fields = [Field(self.title, self.title, 0), Field(end, end, 0)]
        self._last = None
        self._draw(fields)
        self._bar.close()

    def __enter__(self) -> "ProgressDisplay":
        return self

    def __exit__(self, kind, value, traceback) -> None:
        self.close(done=kind is None)


def wanted(quiet: bool, stream: TextIO | None = None) -> bool:
    """Whether to show progress: not asked to be quiet, and writing to a terminal."""
    stream = stream or sys.stderr
    return not quiet and hasattr(stream, "isatty") and stream.isatty()
