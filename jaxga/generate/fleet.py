"""Several security centres and UAV types for a generated factory (``--depots``, ``--types``).

The scenario is named ``factory{points}-s{seed}-c{D}t{T}`` (unless ``name`` is given). The
known plan stays the one of a single centre and type: every route flies the paper's
quadcopter (type ``t1``) from the first centre (``c1``), where as many of it stand as the
one-type fleet had, so the plan stays feasible. The other centres stand on free ground cells
spread over the map, each with one ``t1``; each other type ``tk`` is faster, has a larger
battery and dearer rates (k - 1 steps of :data:`TYPE_STEPS` above the paper's numbers), with
1 or 2 UAVs at every centre; and a share of the points (:data:`T1_ONLY_SHARE`) allows ``t1``
only (points beside the halls, say, where only the small quadcopter may fly).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .layout import cell_centre
from .options import Options

# Per type step: the factor added to speed, battery limits, fixed cost and rates.
TYPE_STEPS = {"speed": 0.25, "cruise_limit": 0.5, "hover_limit": 0.5, "fixed": 0.25,
              "flight_per_m": 0.5, "hover_per_s": 0.5}
T1_ONLY_SHARE = 0.1
# Least distance between two centres, as a share of the map's width.
CENTRE_GAP = 0.3


def centre_cells(rng: np.random.Generator, count: int, first: tuple[int, int, int],
                 region: np.ndarray, taken: set) -> list[tuple[int, int, int]]:
    """``count`` centre cells: ``first``, then free ground cells of ``region`` (bool of the
    grid's shape) not in ``taken``, each at least :data:`CENTRE_GAP` of the width from the
    others where the map allows (else the farthest free cell)."""
    xs, ys = np.nonzero(region[:, :, 0])
    free = [(int(x), int(y), 0) for x, y in zip(xs, ys) if (int(x), int(y), 0) not in taken]
    cells = [first]
    gap = CENTRE_GAP * region.shape[0]
    for _ in range(count - 1):
        apart = np.array([min(np.hypot(c[0] - x, c[1] - y) for x, y, _ in cells)
                          for c in free])
        far = np.flatnonzero(apart >= gap)
        pick = int(rng.choice(far)) if far.size else int(np.argmax(apart))
        cells.append(free.pop(pick))
    return cells


def with_fleet(document: dict[str, Any], opts: Options, rng: np.random.Generator,
               cells: list[tuple[int, int, int]], types: int) -> dict[str, Any]:
    """The generated document with centres at ``cells`` (the first the depot's) and
    ``types`` UAV types (see the module docstring)."""
    ids = [f"c{k + 1}" for k in range(len(cells))]  # c1, t1: KNOWN_VEHICLE
    fleet, costs = document["fleet"], document["costs"]
    tables = []
    for k in range(types):
        step = {name: 1.0 + share * k for name, share in TYPE_STEPS.items()}
        count = ({c: (fleet["size"] if c == ids[0] else 1) for c in ids} if k == 0 else
                 {c: int(rng.integers(1, 3)) for c in ids})
        tables.append({
            "name": f"t{k + 1}",
            "speed": float(opts.speed) * step["speed"],
            "cruise_limit": float(opts.cruise_limit) * step["cruise_limit"],
            "hover_limit": float(opts.hover_limit) * step["hover_limit"],
            "count": count,
            **({} if k == 0 else {name: costs[name] * step[name]
                                  for name in ("fixed", "flight_per_m", "hover_per_s")}),
        })
    points = [dict(p) for p in document["points"]]
    if types > 1:
        for p in points:
            if rng.random() < T1_ONLY_SHARE:
                p["types"] = ["t1"]
    out = {k: v for k, v in document.items() if k not in ("depot", "fleet", "points")}
    if opts.name is None:  # not the one-type factory's name
        out["name"] = f"{document['name']}-c{len(cells)}t{types}"
    return {**out, "depots": [{"id": c, "position": cell_centre(cell, opts.resolution)}
                              for c, cell in zip(ids, cells)],
            "fleet": {"types": tables}, "points": points}
