"""The generated scenario as a document, and as the TOML file that names its known plan."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..grid import Grid, obstacle_table
from ..output import write_text
from ..toml_text import to_toml
from .options import Options

# The centre and type of the known plan's routes with several centres or types.
KNOWN_VEHICLE = "c1/t1"
# Table 3 of the paper, as in factory20.
PAPER_COSTS = {"fixed": 100.0, "flight_per_m": 0.002, "hover_per_s": 0.001,
               "early_per_s": 0.167, "late_per_s": 16.7}


def scenario_document(opts: Options, points: int, seed: int, grid: Grid, depot: list[float],
                      positions: list[list[float]], service: np.ndarray, windows: np.ndarray,
                      tolerances: np.ndarray, fleet: int) -> dict[str, Any]:
    """The scenario document (docs/scenarios.md); windows and tolerances (n, 2) seconds."""
    return {
        "name": opts.name or f"factory{points}-s{seed}",
        "grid": {"shape": list(grid.shape), "resolution": float(grid.resolution),
                 "connectivity": 26,
                 "obstacles": [obstacle_table(ob) for ob in grid.obstacles]},
        "depot": {"position": depot},
        "fleet": {"size": fleet, "speed": float(opts.speed),
                  "cruise_limit": float(opts.cruise_limit),
                  "hover_limit": float(opts.hover_limit)},
        "costs": dict(PAPER_COSTS),
        "timing": {"policy": opts.policy},
        "points": [
            {"id": k + 1, "position": positions[k], "window": windows[k].tolist(),
             "tolerance": tolerances[k].tolist(), "service": float(service[k])}
            for k in range(points)
        ],
    }


def format_routes(plan: Sequence[Sequence[int]], vehicle: str | None = None) -> str:
    """A plan in the command-line form of ``jaxga evaluate --routes``, each route led by
    ``vehicle`` (``CENTRE/TYPE``) where given.

    Examples:
        >>> format_routes([[3, 7], [1, 2]])
        '0-3-7-0;0-1-2-0'
        >>> format_routes([[3]], "c1/t1")
        'c1/t1: 0-3-0'
    """
    lead = "" if vehicle is None else f"{vehicle}: "
    return ";".join(lead + "-".join(str(i) for i in (0, *route, 0)) for route in plan)


def known_vehicle(document: dict[str, Any]) -> str | None:
    """``CENTRE/TYPE`` of the known plan's routes in a generated document of several centres
    or types (:mod:`jaxga.generate.fleet`: type ``t1`` from centre ``c1``); None for one."""
    return KNOWN_VEHICLE if "depots" in document else None


def scenario_text(document: dict[str, Any], plan: Sequence[Sequence[int]], *,
                  comments: Sequence[str] = ()) -> str:
    """The TOML file of a generated scenario: ``comments`` (e.g. the command that made it),
    then the known feasible plan, as leading comments, then the document."""
    return to_toml(document, comments=(
        *comments,
        "A random factory scenario (jaxga.generate); its windows are built around this plan,",
        "which is feasible under the policies wait, no_wait and flexible:",
        f"known feasible plan: {format_routes(plan, known_vehicle(document))}",
    ))


def write_scenario(path: str | Path, document: dict[str, Any], plan: Sequence[Sequence[int]],
                   *, comments: Sequence[str] = ()) -> Path:
    """Write :func:`scenario_text` to ``path`` atomically (creating its folder); returns it."""
    return write_text(path, scenario_text(document, plan, comments=comments))
