"""Solomon's VRPTW instances (1987) as scenarios: the benchmark the routing field keeps score on.

A file holds the instance's name, its fleet size and vehicle capacity, and one row per node
(the depot first): number, x, y, demand, ready time, due date, service time. As a scenario
(docs/solomon.md):

- distances are Euclidean between the positions, in double precision (``distances="exact"``,
  the heuristics' convention, whose totals are quoted to 2 decimals) or each truncated to one
  decimal (``"truncated"``, the exact methods' convention); travel time equals distance
  (speed 1);
- the windows are hard: tolerance window = agreed window = [ready, due], policy ``wait``;
- the demand is each point's ``load``, the vehicle capacity the fleet's ``capacity``;
- the batteries never bind: every customer's due date leaves time to fly home by the depot's
  due date, so a feasible route lasts at most that long, and each battery holds twice it;
- costs: 1 per unit of distance, nothing for service or waiting, and a fixed cost per vehicle
  that makes the objective hierarchical (``objective="hierarchical"``: fewest vehicles, then
  least distance) or nothing (``"distance"``: least distance, vehicles free). The hierarchical
  fixed cost exceeds the distance of every plan: a route is never longer than the round trips
  from the depot to each of its customers (triangle inequality), so it is their sum over all
  customers, plus the one-decimal slack of truncated distances on every leg, plus 1.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .errors import ScenarioError
from .scenario import Scenario
from .scenario_io import scenario_from_matrices

OBJECTIVES = ("hierarchical", "distance")
"""What a Solomon scenario minimises: vehicles then distance, or distance alone."""
ROUNDINGS = ("exact", "truncated")
"""How distances are computed: double precision, or each truncated to one decimal."""
COLUMNS = 7  # number, x, y, demand, ready time, due date, service time


def read_solomon(path: str | Path, *, customers: int | None = None, distances: str = "exact",
                 objective: str = "hierarchical") -> Scenario:
    """A Solomon VRPTW instance file as a scenario (see the module docstring).

    Args:
        path: the instance file (Solomon's text format).
        customers: keep the depot and the first ``customers`` customers (the 25- and
            50-customer versions of the literature); None keeps all.
        distances: ``"exact"`` (double precision) or ``"truncated"`` (one decimal).
        objective: ``"hierarchical"`` (vehicles, then distance) or ``"distance"``.

    Raises:
        ScenarioError: the file cannot be read or is not in the format, naming the file and
            the line; or an argument is out of range.

    Example: ``read_solomon("C101.txt", customers=25)`` is C101's 25-customer version: 25
    points, a fleet of 25 with capacity 200.
    """
    source = str(path)
    if distances not in ROUNDINGS:
        raise ScenarioError(f"{source}: distances: must be one of {', '.join(map(repr, ROUNDINGS))}"
                            f" (got {distances!r})")
    if objective not in OBJECTIVES:
        raise ScenarioError(f"{source}: objective: must be one of "
                            f"{', '.join(map(repr, OBJECTIVES))} (got {objective!r})")
    name, fleet, capacity, rows = _parse(source)
    if customers is not None:
        if isinstance(customers, bool) or not isinstance(customers, int) or not (
                1 <= customers <= len(rows) - 1):
            raise ScenarioError(f"{source}: customers: must be a whole number from 1 to "
                                f"{len(rows) - 1} (got {customers!r})")
        rows = rows[:customers + 1]
        name = f"{name}.{customers}"
    positions = rows[:, 1:3]
    matrix = np.hypot(*(positions[:, None, :] - positions[None, :, :]).transpose(2, 0, 1))
    if distances == "truncated":
        matrix = np.floor(matrix * 10.0 + 1e-9) / 10.0
    slack = 0.1 * (len(rows) - 1 + fleet) if distances == "truncated" else 0.0
    fixed = float(matrix[0, 1:].sum() + matrix[1:, 0].sum() + slack + 1.0)
    scenario = field_scenario(source, name, matrix, windows=rows[:, 4:6], service=rows[1:, 6],
                              load=rows[1:, 3], capacity=capacity, fleet=fleet,
                              positions=positions, ids=rows[1:, 0].astype(int),
                              fixed=fixed if objective == "hierarchical" else 0.0)
    return scenario.with_source(source, reader={"format": "solomon", "customers": customers,
                                                "distances": distances, "objective": objective})


def field_scenario(source: str, name: str, matrix: np.ndarray, *, windows: np.ndarray,
                   service: np.ndarray, load: np.ndarray, capacity: float | None, fleet: int,
                   positions: np.ndarray | None, ids: np.ndarray, fixed: float) -> Scenario:
    """A routing benchmark's instance as a scenario, in the conventions of the module
    docstring: hard windows, travel time = distance, batteries that never bind, a cost of 1
    per unit of distance and ``fixed`` per vehicle.

    Args:
        source: the file, for messages. name: the scenario's name.
        matrix: (n + 1, n + 1) distances, the depot first.
        windows: (n + 1, 2) [ready, due] of the depot and the customers.
        service, load: (n,) each customer's service time and demand.
        capacity: each vehicle's (None: no limit). fleet: the vehicles.
        positions: (n + 1, 2) or None. ids: (n,) the customers' numbers in the file.
        fixed: the cost per vehicle (above any plan's distance for a hierarchical objective).

    Raises:
        ScenarioError: a customer whose due date, service and way home pass the depot's due
            date (the depot's window would be a constraint of its own), or a value the
            scenario's checks refuse; each naming ``source``.
    """
    horizon = float(windows[0, 1])
    finish = windows[1:, 1] + service + matrix[1:, 0]
    if (late := np.flatnonzero(finish > horizon + 1e-9)).size:
        k = int(late[0])
        raise ScenarioError(
            f"{source}: customer {int(ids[k])}: its due date {windows[k + 1, 1]:g} + service "
            f"{service[k]:g} + {matrix[k + 1, 0]:.2f} back to the depot passes the depot's due "
            f"date {horizon:g}: the depot's due date would be a constraint of its own, which the "
            "reader does not model (docs/solomon.md)")
    try:
        return scenario_from_matrices(
            matrix, windows=windows[1:], service=service, positions=positions, ids=ids,
            load=load, policy="wait", name=name,
            fleet={"size": fleet, "speed": 1.0, "cruise_limit": 2.0 * horizon,
                   "hover_limit": 2.0 * horizon,
                   **({} if capacity is None else {"capacity": capacity})},
            costs={"fixed": fixed, "flight_per_m": 1.0, "hover_per_s": 0.0, "early_per_s": 0.0,
                   "late_per_s": 0.0},
        )
    except ScenarioError as exc:  # its messages name the function, not the file
        raise ScenarioError(f"{source}: {exc}") from None


def _parse(source: str) -> tuple[str, int, float, np.ndarray]:
    """(name, fleet size, capacity, rows (n + 1, 7) float64 with the depot first) of a file."""
    try:
        lines = Path(source).read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{source}: not UTF-8 text (byte {exc.start})") from None
    words = [(k + 1, line.split()) for k, line in enumerate(lines)]
    words = [(k, w) for k, w in words if w]
    if not words:
        raise ScenarioError(f"{source}: empty file (expected a Solomon VRPTW instance)")
    name = words[0][1][0]
    heading = [k for k, (_, w) in enumerate(words) if w[0].upper() in ("VEHICLE", "CUSTOMER")]
    if len(heading) != 2 or words[heading[0]][1][0].upper() != "VEHICLE":
        raise ScenarioError(f"{source}: expected a VEHICLE block, then a CUSTOMER block "
                            "(Solomon's format)")
    vehicle = [(k, w) for k, w in words[heading[0] + 1:heading[1]] if _numeric(w)]
    if len(vehicle) != 1 or len(vehicle[0][1]) != 2:
        raise ScenarioError(f"{source}: VEHICLE: expected one line 'NUMBER CAPACITY'")
    line, (number, capacity) = vehicle[0]
    fleet, capacity = _number(source, line, number, whole=True), _number(source, line, capacity)
    rows = []
    for line, w in words[heading[1] + 1:]:
        if not _numeric(w):
            if rows:
                raise ScenarioError(f"{source}: line {line}: expected {COLUMNS} numbers, got "
                                    f"{' '.join(w)!r}")
            continue  # the column header
        if len(w) != COLUMNS:
            raise ScenarioError(f"{source}: line {line}: expected {COLUMNS} numbers (number, x, "
                                f"y, demand, ready time, due date, service time), got {len(w)}")
        rows.append([_number(source, line, x) for x in w])
    if len(rows) < 2:
        raise ScenarioError(f"{source}: CUSTOMER: expected the depot and at least one customer")
    table = np.asarray(rows, dtype=np.float64)
    if table[0, 0] != 0 or len(np.unique(table[:, 0])) != len(table):
        raise ScenarioError(f"{source}: CUSTOMER: the depot must be number 0 and the numbers "
                            "distinct")
    return name, int(fleet), capacity, table


def _numeric(words: list[str]) -> bool:
    try:
        [float(w) for w in words]
    except ValueError:
        return False
    return True


def _number(source: str, line: int, text: str, whole: bool = False) -> float:
    value = float(text)
    if not math.isfinite(value) or value < 0 or (whole and value != int(value)):
        kind = "a whole number" if whole else "a finite number"
        raise ScenarioError(f"{source}: line {line}: expected {kind} >= 0 (got {text!r})")
    return value
