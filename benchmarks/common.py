"""Shared helpers of the benchmark scripts: the machine's description and result files."""

from __future__ import annotations

import datetime
import json
import os
import platform
from importlib.metadata import version
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def machine() -> dict:
    """CPU model, cores, memory, Python, library versions and the JAX backend."""
    import jax

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        pages = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        memory = f"{pages / 2**30:.0f} GiB"
    except (ValueError, OSError):
        memory = "unknown"
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory": memory,
        "python": platform.python_version(),
        "jax": version("jax"),
        "jaxlib": version("jaxlib"),
        "numpy": version("numpy"),
        "jaxga": version("jaxga"),
        "backend": jax.default_backend(),
        "devices": [str(d) for d in jax.devices()],
    }


def peer_record() -> dict:
    """The load average while peers ran and the peers' versions, for a result file."""
    return {"load_average": os.getloadavg(),
            "peer_versions": {"ortools": version("ortools"), "pyvrp": version("pyvrp")}}


def write_result(name: str, data: dict) -> Path:
    """Write ``benchmarks/results/<name>.json`` with the machine and the date added."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{name}.json"
    document = {"name": name, "date": datetime.date.today().isoformat(), "machine": machine(),
                **data}
    partial = path.with_suffix(".json.partial")
    partial.write_text(json.dumps(document, indent=1) + "\n")
    partial.replace(path)  # atomic: a reader never sees half a file
    return path
