"""VRPLIB instances (CVRPLIB's CVRP and VRPTW files, and the DIMACS challenge's) as
scenarios, read by the ``vrplib`` package (the PyVRP team's reader of the format).

The scenario follows the conventions of Solomon's instances (:mod:`jaxga.solomon`,
docs/solomon.md): travel time = distance, hard windows under policy ``wait``, each node's
``DEMAND`` its load and ``CAPACITY`` the vehicles', batteries that never bind, a cost of 1
per unit of distance and a fixed cost per vehicle that makes the objective hierarchical
(or none). Besides:

- distances: ``EDGE_WEIGHT_SECTION`` as given, or, from ``NODE_COORD_SECTION``, Euclidean
  in double precision (``distances="exact"``; ``EUC_2D``) or rounded to the nearest whole
  number (``"round"``: TSPLIB's ``nint``, the convention of CVRPLIB's X instances, whose
  best known values count whole distances); ``FLOOR_2D``, ``CEIL_2D`` and ``EXACT_2D``
  (thousandths) as TSPLIB defines them;
- a CVRP file (no ``TIME_WINDOW_SECTION``) gets windows that never bind: every customer
  from 0 to a horizon in which any route fits (the longest leg into each node and every
  service, summed), the depot to twice it; demands need a ``CAPACITY``;
- one depot (``DEPOT_SECTION``; without one, node 1), which becomes node 0; the customers
  are numbered 1..n in file order (for a file whose depot comes first, the node number less
  one, as CVRPLIB's solution files number them);
- the hierarchical fixed cost bounds any plan's distance for any matrix: the longest leg
  into each customer, plus the fleet times the longest leg into the depot, plus 1;
- the fleet: ``vehicles`` when given, else the file's ``VEHICLES``, else one per customer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import ScenarioError
from .scenario import Scenario
from .solomon import OBJECTIVES, field_scenario

ROUNDINGS = ("exact", "round")
"""How Euclidean distances from coordinates are taken: double precision, or whole numbers."""
ROUNDED = {"EUC_2D": lambda d: d, "FLOOR_2D": np.floor, "CEIL_2D": np.ceil,
           "EXACT_2D": lambda d: np.round(d * 1000.0), "round": lambda d: np.floor(d + 0.5)}
"""Distances from exact Euclidean ones per EDGE_WEIGHT_TYPE (TSPLIB's), and ``round``."""


def read_vrplib(path: str | Path, *, distances: str = "exact", objective: str = "hierarchical",
                vehicles: int | None = None) -> Scenario:
    """A VRPLIB instance file as a scenario (see the module docstring).

    Args:
        path: the instance file (VRPLIB's text format).
        distances: ``"exact"`` or ``"round"`` (Euclidean coordinates only).
        objective: ``"hierarchical"`` (vehicles, then distance) or ``"distance"``.
        vehicles: the fleet size (default: the file's ``VEHICLES``, else one per customer).

    Raises:
        ScenarioError: the file cannot be read or is not a single-depot instance the reader
            takes, naming the file and what is wrong; or an argument is out of range.
    """
    import vrplib  # noqa: PLC0415 (only this reader needs it)

    source = str(path)
    for field, value, allowed in (("distances", distances, ROUNDINGS),
                                  ("objective", objective, OBJECTIVES)):
        if value not in allowed:
            raise ScenarioError(f"{source}: {field}: must be one of "
                                f"{', '.join(map(repr, allowed))} (got {value!r})")
    try:
        data = vrplib.read_instance(source, compute_edge_weights=False)
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot be read: {exc.strerror or exc}") from None
    except (ValueError, IndexError, KeyError, TypeError, RuntimeError) as exc:
        raise ScenarioError(f"{source}: not a VRPLIB instance the reader takes ({exc})") from None
    size = _number(source, data, "dimension", 0)
    if not float(size).is_integer() or size < 2:
        raise ScenarioError(f"{source}: DIMENSION: expected a whole number >= 2 (got {size!r})")
    size = int(size)
    kind = data.get("edge_weight_type")
    if distances == "round" and kind != "EUC_2D":
        raise ScenarioError(f"{source}: distances: 'round' is for EUC_2D coordinates "
                            f"(EDGE_WEIGHT_TYPE is {kind!r})")
    coords = None
    if "node_coord" in data:
        coords = _table(source, data, "node_coord", (size, None), "rows of coordinates")[:, :2]
    matrix = _distances(source, data, size, distances, coords)
    order = _depot_first(source, data, size)
    matrix = matrix[np.ix_(order, order)]
    demand = _section(source, data, "demand", size, order)
    service = _section(source, data, "service_time", size, order)
    if "time_window" in data:
        windows = _table(source, data, "time_window", (size, 2), "rows of [ready, due]")[order]
    else:
        # Any route fits: it enters each customer once and the depot once, by legs no
        # longer than the longest into each (the matrix need not keep the triangle
        # inequality).
        longest_in = matrix.max(axis=0)
        horizon = float(longest_in.sum() + service.sum() + 1.0)
        windows = np.tile([0.0, horizon], (size, 1))
        windows[0, 1] = 2.0 * horizon
    fleet = _fleet(source, data, vehicles, size - 1)
    capacity = _number(source, data, "capacity", None)
    if capacity is None and demand[1:].any():
        raise ScenarioError(f"{source}: CAPACITY: missing, and the customers have demands")
    scenario = field_scenario(
        source, str(data.get("name", Path(source).stem)), matrix, windows=windows,
        service=service[1:], load=demand[1:], fleet=fleet, capacity=capacity,
        positions=None if coords is None else coords[order], ids=np.arange(1, size),
        fixed=_fixed(matrix, fleet) if objective == "hierarchical" else 0.0)
    return scenario.with_source(source, reader={"format": "vrplib", "distances": distances,
                                                "objective": objective, "vehicles": vehicles})


def _distances(source: str, data: dict, size: int, distances: str,
               coords: np.ndarray | None) -> np.ndarray:
    """(size, size) the explicit edge weights, or the distances between ``coords`` (size, 2)
    as the type says (Euclidean by ``np.hypot``, exact to the last bit, which ``vrplib``'s
    expansion of the square is not)."""
    kind = data.get("edge_weight_type")
    if "edge_weight" in data:
        matrix = np.asarray(data["edge_weight"], dtype=np.float64)
    elif kind in ROUNDED and coords is not None:
        exact = np.hypot(*(coords[:, None, :] - coords[None, :, :]).transpose(2, 0, 1))
        matrix = (ROUNDED[kind] if distances == "exact" else ROUNDED["round"])(exact)
    else:
        raise ScenarioError(f"{source}: EDGE_WEIGHT_TYPE {kind!r}: expected an "
                            "EDGE_WEIGHT_SECTION or coordinates of type "
                            f"{', '.join(k for k in ROUNDED if k != 'round')}")
    if matrix.shape != (size, size) or not np.isfinite(matrix).all():
        raise ScenarioError(f"{source}: expected finite distances between the DIMENSION {size} "
                            f"nodes (got shape {matrix.shape})")
    return matrix


def _table(source: str, data: dict, key: str, shape: tuple, what: str) -> np.ndarray:
    """A numeric section of ``shape`` (None: 2 or more columns), finite."""
    try:
        table = np.asarray(data[key], dtype=np.float64)
    except (TypeError, ValueError):
        table = np.zeros((0,))
    rows, columns = shape
    fits = (table.ndim == 2 and table.shape[0] == rows
            and (table.shape[1] == columns if columns else table.shape[1] >= 2))
    if not fits or not np.isfinite(table).all():
        raise ScenarioError(f"{source}: {key.upper()}_SECTION: expected {rows} {what} of "
                            "finite numbers")
    return table


def _depot_first(source: str, data: dict, size: int) -> np.ndarray:
    """The node order with the depot first, the customers in file order."""
    depots = np.atleast_1d(np.asarray(data.get("depot", [0]))).astype(int).ravel()
    if depots.size != 1:
        raise ScenarioError(f"{source}: DEPOT_SECTION: one depot is supported "
                            f"(got {depots.size}: nodes {(depots + 1).tolist()})")
    depot = int(depots[0])
    if not 0 <= depot < size:
        raise ScenarioError(f"{source}: DEPOT_SECTION: node {depot + 1} is not one of the "
                            f"{size} nodes")
    return np.array([depot] + [k for k in range(size) if k != depot])


def _section(source: str, data: dict, key: str, size: int, order: np.ndarray) -> np.ndarray:
    """A per-node section (a single value applies to every node; absent: zeros), in
    ``order``."""
    try:
        values = np.asarray(data.get(key, 0.0), dtype=np.float64)
    except (TypeError, ValueError):
        values = np.array([np.nan])
    if values.ndim == 0:
        values = np.full(size, float(values))
    if values.shape != (size,) or not np.isfinite(values).all() or (values < 0).any():
        raise ScenarioError(f"{source}: {key.upper()}: expected {size} finite values >= 0")
    return values[order]


def _number(source: str, data: dict, key: str, default: float | None) -> float | None:
    """A specification's number (``default`` when absent)."""
    value = data.get(key, default)
    try:
        return None if value is None else float(value)
    except (TypeError, ValueError):
        raise ScenarioError(f"{source}: {key.upper()}: expected a number (got {value!r})"
                            ) from None


def _fixed(matrix: np.ndarray, fleet: int) -> float:
    """A fixed cost per vehicle above any plan's distance, for any matrix (rounded distances
    need not keep the triangle inequality): a plan enters each customer once and the depot
    once per vehicle, each by a leg no longer than the longest into that node. With the
    default fleet of one vehicle per customer it is large: the engine's float32 cost then
    resolves distance more coarsely (give ``vehicles``)."""
    longest_in = matrix.max(axis=0)
    return float(longest_in[1:].sum() + fleet * longest_in[0] + 1.0)


def _fleet(source: str, data: dict, vehicles: int | None, customers: int) -> int:
    fleet = vehicles if vehicles is not None else data.get("vehicles", customers)
    try:
        whole = not isinstance(fleet, bool) and float(fleet).is_integer() and fleet >= 1
    except (TypeError, ValueError):
        whole = False
    if not whole:
        raise ScenarioError(f"{source}: vehicles: must be a whole number >= 1 (got {fleet!r})")
    return int(fleet)
