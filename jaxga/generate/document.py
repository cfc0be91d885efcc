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


def format_routes(plan: Sequence[Sequence[int]]) -> str:
    """A plan in the command-line form of ``jaxga evaluate --routes``.

    Examples:
        >>> format_routes([[3, 7], [1, 2]])
        '0-3-7-0;0-1-2-0'
    """
    return ";".join("-".join(str(i) for i in (0, *route, 0)) for route in plan)


def scenario_text(document: dict[str, Any], plan: Sequence[Sequence[int]], *,
                  comments: Sequence[str] = ()) -> str:
    """The TOML file of a generated scenario: ``comments`` (e.g. the command that made it),
    then the known feasible plan, as leading comments, then the document."""
    return to_toml(document, comments=(
        *comments,
        "A random factory scenario (jaxga.generate); its windows are built around this plan,",
        "which is feasible under the policies wait, no_wait and flexible:",
        f"known feasible plan: {format_routes(plan)}",
    ))


def write_scenario(path: str | Path, document: dict[str, Any], plan: Sequence[Sequence[int]],
                   *, comments: Sequence[str] = ()) -> Path:
    """Write :func:`scenario_text` to ``path`` atomically (creating its folder); returns it."""
    return write_text(path, scenario_text(document, plan, comments=comments))
