"""The memory a compiled batch needs, checked against what the machine has before it runs.

XLA reports, for a compiled program, the bytes of its arguments, outputs and temporaries on
each device; host devices share the machine's memory, so a batch laid over D of them needs D
times that. A batch that would not fit is refused with the figures, before it runs, rather
than swapping the machine to a halt or dying midway.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import ParameterError

# Share of the available memory a batch may take (the rest: Python, JAX, the oracle).
HEADROOM = 0.85


def program_bytes(compiled, devices: int) -> int:
    """Bytes ``compiled`` (a ``jax.stages.Compiled``) needs over ``devices`` devices; 0 when
    the backend does not say."""
    try:
        m = compiled.memory_analysis()
        per_device = m.temp_size_in_bytes + m.argument_size_in_bytes + m.output_size_in_bytes
    except (AttributeError, NotImplementedError, TypeError):
        return 0
    return int(per_device) * devices


def available_bytes() -> int | None:
    """Memory the machine can give now (Linux ``MemAvailable``), None when unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_fits(needed: int, runs: int, population: int, available: int | None = None) -> None:
    """Refuse a batch of ``runs`` runs that needs ``needed`` bytes when they are not there.

    Raises:
        ParameterError: naming the batch, the bytes it needs and those available.
    """
    available = available_bytes() if available is None else available
    if available is None or needed <= HEADROOM * available:
        return
    per_run = needed / max(runs, 1)
    fits = int(HEADROOM * available // per_run) if per_run else 0
    raise ParameterError(
        f"batch: {runs} run(s) of population {population} need about {needed / 2**30:.1f} GiB, "
        f"{available / 2**30:.1f} GiB is available; run at most {fits} per call (fewer seeds "
        "or settings), or a smaller population")
