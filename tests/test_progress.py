"""The progress line: one line that fits its width, stages, best cost, an ETA, a clean end."""

from __future__ import annotations

import io

import pytest

from jaxga.progress import Field, Progress, ProgressDisplay, Task, fit, wanted


class Clock:
    """A clock the test moves by hand."""

    def __init__(self):
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def draws(stream: io.StringIO) -> list[str]:
    """Every state of the line written to ``stream``, trailing padding removed."""
    return [part.rstrip() for part in stream.getvalue().rstrip("\n").split("\r") if part.strip()]


def feed(width: int, descent: bool = True):
    """A compare of two variants drawn at ``width``: GA chunks, a descent stage, the end."""
    stream, clock = io.StringIO(), Clock()
    tasks = [Task("hybrid", 4, 20), Task("sga", 4, 20)]
    with ProgressDisplay("compare factory20-open", tasks, descent=descent, stream=stream,
                         width=width, clock=clock) as display:
        for label in ("hybrid", "sga"):
            callback = display.task(label)
            for stage, best in ((1, 402.5), (2, 302.3)):
                for generation in (10, 20):
                    clock.now += 1.0
                    callback(Progress(stage, generation, 20, best + 20 - generation, 4, clock.now))
    return stream.getvalue(), draws(stream)


@pytest.mark.parametrize("width", [40, 60, 79, 119, 200])
def test_every_draw_fits_the_width(width):
    """No state of the line is longer than the width it was given, whatever the width."""
    _, states = feed(width)
    assert len(states) > 8
    assert max(len(s) for s in states) <= width


def test_the_line_names_variant_stage_generation_and_best_cost():
    """A wide line shows the command, the variant, the stage with g/G, runs and the best cost."""
    _, states = feed(160)
    assert any(s.startswith("compare factory20-open | hybrid 1/2 | GA 10/20 | best 412.50 yuan")
               for s in states)
    assert any("sga 2/2 | descent 2 20/20 | best 302.30 yuan" in s and "4 runs" in s
               for s in states)


def test_it_ends_cleanly_with_the_total_time():
    """After the last update the line says how long the command took and ends with a newline."""
    text, states = feed(100)
    assert text.endswith("\n") and text.count("\n") == 1
    assert states[-1].startswith("compare factory20-open | done in 0:08")


def test_a_narrow_line_keeps_what_matters_most():
    """At 70 columns the variant, the stage and the best cost stay; runs and elapsed go first."""
    _, states = feed(70)
    last = [s for s in states if "descent 2 20/20" in s][-1]
    assert "sga 2/2" in last and "best 302.30" in last
    assert "runs" not in last and "elapsed" not in last


def test_eta_covers_the_whole_command_and_marks_descent():
    """The ETA counts the rest of this stage and every later task at the measured rate, and
    adds what one descent stage may take; the compiling first chunk does not count."""
    stream, clock = io.StringIO(), Clock()
    tasks = [Task("hybrid", 2, 20), Task("aga", 2, 20)]
    display = ProgressDisplay("compare f", tasks, descent=True, stream=stream, width=200,
                              clock=clock)
    callback = display.task("hybrid")
    clock.now = 30.0  # compilation: no rate yet
    callback(Progress(1, 10, 20, 500.0, 2, 30.0))
    assert "ETA ?" in draws(stream)[-1]
    clock.now = 31.0  # 10 generations x 2 runs in 1 s
    callback(Progress(1, 20, 20, 450.0, 2, 31.0))
    assert "ETA 0:02 +0:02/descent" in draws(stream)[-1]  # aga's 40 run-generations left
    display.close()


def test_eta_takes_each_batch_size_at_its_own_rate():
    """A batch size not run yet is estimated at the nearest size's rate per run-generation;
    once it has run two chunks, at its own rate."""
    stream, clock = io.StringIO(), Clock()
    tasks = [Task("Table 5", 2, 20), Task("Tables 6-9", 20, 30)]
    display = ProgressDisplay("paper", tasks, stream=stream, width=200, clock=clock)
    variant = display.task("Table 5")
    for clock.now, generation in ((30.0, 10), (31.0, 20)):  # 20 run-generations in 1 s
        variant(Progress(1, generation, 20, 400.0, 2, clock.now))
    assert "ETA 0:30" in draws(stream)[-1]  # the sweep's 600 run-generations at 20 per s
    sweep = display.task("Tables 6-9")
    for clock.now, generation in ((40.0, 10), (42.0, 20)):  # 200 run-generations in 2 s
        sweep(Progress(1, generation, 30, 400.0, 20, clock.now))
    assert "ETA 0:02" in draws(stream)[-1]  # its last 10 generations at 100 per s
    display.close()


def test_eta_without_descent_has_no_mark():
    """With the fleet descent off (the paper's GA) the ETA carries no descent mark."""
    text, _ = feed(200, descent=False)
    assert "ETA" in text and "descent" not in text.replace("descent 2", "")


def test_an_interrupted_command_says_it_stopped():
    """Leaving the display through an exception ends the line with 'stopped after'."""
    stream = io.StringIO()
    with pytest.raises(KeyboardInterrupt):
        with ProgressDisplay("solve f", [Task("", 1, 10)], stream=stream, width=80) as display:
            display.task("")(Progress(1, 5, 10, 300.0, 1, 1.0))
            raise KeyboardInterrupt
    assert draws(stream)[-1].startswith("solve f | stopped after")
    assert stream.getvalue().endswith("\n")


def test_fit_shortens_before_it_drops():
    """fit uses the short form of the least needed field first, and drops fields only then."""
    fields = [Field("solve f20", "solve f20", 0), Field("best 1.00 yuan", "best 1.00", 1),
              Field("elapsed 0:05", "0:05", 2)]
    assert fit(fields, 80) == "solve f20 | best 1.00 yuan | elapsed 0:05"
    assert fit(fields, 36) == "solve f20 | best 1.00 yuan | 0:05"
    assert fit(fields, 25) == "solve f20 | best 1.00"
    assert fit(fields, 5) == "solve"


def test_wanted_only_on_a_terminal():
    """Progress is wanted on a terminal unless quiet, never on a plain stream."""
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    assert wanted(False, Terminal()) and not wanted(True, Terminal())
    assert not wanted(False, io.StringIO())
