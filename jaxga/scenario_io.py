"""Scenario documents in: TOML files read and validated into a :class:`Scenario`, and a
scenario built from a distance matrix (:mod:`jaxga.toml_text` writes documents back as TOML
text).

A scenario is named by path or by the name of a shipped scenario (``factory20``); its document
is checked once, here, by :mod:`jaxga.validate`, and every error names the source, the field and
the offending value. docs/scenarios.md describes the document.

"""

from __future__ import annotations

import dataclasses
import importlib.resources
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ScenarioError
from .grid import Grid
from .params import POLICIES
from .scenario import Centre, Costs, Fleet, Scenario, UavType
from .validate import (MAX_ID, MAX_LOAD, METRICS, DocumentChecks, check_placement,
                       check_windows)

MATRIX_SOURCE = "scenario_from_matrices"


def shipped_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package, sorted."""
    root = importlib.resources.files("jaxga.scenarios")
    return sorted(p.name[: -len(".toml")] for p in root.iterdir() if p.name.endswith(".toml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario.

    Args:
        name_or_path: a path to a TOML file, or the name of a shipped scenario
            (see :func:`shipped_scenarios`), e.g. ``"factory20"``.

    Returns:
        The validated :class:`Scenario`.

    Raises:
        ScenarioError: the file is missing, not TOML, or any field is invalid.

    Examples:
        >>> s = load_scenario("factory20-open")
        >>> s.n, s.fleet.size, s.policy
        (20, 5, 'wait')
    """
    path = Path(name_or_path)
    if not _is_file(path):
        shipped = importlib.resources.files("jaxga.scenarios").joinpath(f"{name_or_path}.toml")
        if _is_file(shipped):
            path, source = shipped, str(name_or_path)
        else:
            raise ScenarioError(
                f"scenario {str(name_or_path)!r}: no such file, and no shipped scenario of that "
                f"name (shipped: {', '.join(shipped_scenarios())})"
            )
    else:
        source = str(path)
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{source}: not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: not valid TOML: arrays or tables nested too deeply") from None
    return scenario_from_document(document, source=source)


def _is_file(path) -> bool:
    """Whether ``path`` is a file; False also for a name the OS refuses to look up (too long)."""
    try:
        return path.is_file()
    except OSError:
        return False


def scenario_from_document(document: dict[str, Any], *, source: str = "<memory>") -> Scenario:
    """Validate a TOML-shaped dictionary (docs/scenarios.md) and build the :class:`Scenario`.

    Raises:
        ScenarioError: naming ``source``, the field and the value of the first problem found.
    """
    check = DocumentChecks(source)
    top = check.table(document, "", required=("fleet", "costs", "points"),
                      optional=("name", "timing", "grid", "depot", "depots", "distances"))
    name = check.string(top.get("name", Path(source).stem), "name")
    grid, metric = _read_map(check, top)
    if "depots" in top:
        centres = _read_centres(check, top, metric)
        depot = centres[0].position.tolist()
    else:
        centres, depot = (), _read_depot(check, top, metric)

    centre_ids = tuple(c.id for c in centres) or ("depot",)
    fleet_table, flying = top["fleet"], []
    if isinstance(fleet_table, dict) and "in_flight" in fleet_table:
        flying = fleet_table["in_flight"]
        fleet_table = {k: v for k, v in fleet_table.items() if k != "in_flight"}
    fleet, uav_types = _read_fleet(check, fleet_table, centre_ids)
    if len(centres) > 1 and not uav_types:
        raise ScenarioError(f"{source}: fleet: with several [[depots]], give [[fleet.types]], "
                            "whose count says how many UAVs stand at each centre")
    costs = check.costs(top["costs"])
    t = check.table(top.get("timing", {}), "timing", optional=("policy", "start", "retired"))
    policy = check.choice(t.get("policy", "wait"), "timing.policy", POLICIES)
    start = check.number(t.get("start", 0.0), "timing.start", minimum=0.0)
    retired = _read_retired(check, t.get("retired", []))
    stationed = ({(c, u.name): u.count.get(c, 0) for u in uav_types for c in centre_ids}
                 if uav_types else {("depot", "default"): fleet.size})
    in_flight = check.in_flight(flying, stationed, start,
                                None if depot is None else len(depot))

    ids, positions, windows, tolerances, service, load, allowed = _read_points(
        check, top["points"], depot, tuple(u.name for u in uav_types))
    for k, pid in enumerate(retired):
        if pid in ids:
            raise check.fail(f"timing.retired[{k}]", "a point of the scenario has this id", pid)
    distances = (check.matrix(top["distances"], "distances", len(ids) + 1) if metric == "matrix"
                 else None)
    def located(values):  # positions exist exactly when the depot has one
        return None if depot is None else np.asarray(values, dtype=float)

    scenario = Scenario(
        name=name, grid=grid, depot=located(depot), fleet=fleet, costs=costs, policy=policy,
        ids=np.asarray(ids, dtype=int), positions=located(positions),
        windows=np.asarray(windows, dtype=float), tolerances=np.asarray(tolerances, dtype=float),
        service=np.asarray(service, dtype=float), distances=distances,
        load=None if all(q is None for q in load) else np.array([q or 0.0 for q in load]),
        centres=centres, uav_types=uav_types,
        point_types=None if all(k is None for k in allowed) else tuple(allowed),
        start=start, in_flight=in_flight, retired=retired, source=source,
    )
    if grid is not None:
        check_placement(grid, scenario.node_positions, scenario.node_labels, source=source)
    return scenario


def _read_map(check: DocumentChecks, top: dict[str, Any]) -> tuple[Grid | None, str]:
    """The grid (None without one) and where the distances come from: ``"grid"``,
    ``"euclidean"`` (``[grid] metric = "euclidean"``) or ``"matrix"`` (``distances``)."""
    if "distances" in top:
        if "grid" in top:
            raise ScenarioError(f"{check.source}: distances: a scenario with a [grid] takes its "
                                "distances from it; give one or the other")
        return None, "matrix"
    if "grid" not in top:
        raise ScenarioError(f"{check.source}: grid: missing required key (or give a distances "
                            "matrix)")
    raw = top["grid"]
    metric = (check.choice(raw.get("metric", "grid"), "grid.metric", METRICS)
              if isinstance(raw, dict) else "grid")
    if metric == "euclidean":
        check.table(raw, "grid", required=("metric",))
        return None, metric
    return check.grid(raw), metric


def _read_depot(check: DocumentChecks, top: dict[str, Any], metric: str) -> list[float] | None:
    """The depot's position: 3 numbers on a grid, 2 or 3 without one; None when a given matrix
    comes without positions."""
    if metric == "matrix":
        d = check.table(top.get("depot", {}), "depot", optional=("position",))
        if "position" not in d:
            return None
    else:
        if "depot" not in top:
            raise ScenarioError(f"{check.source}: depot: missing required key")
        d = check.table(top["depot"], "depot", required=("position",))
    return check.coordinates(d["position"], "depot.position", 3 if metric == "grid" else (2, 3))


def _read_centres(check: DocumentChecks, top: dict[str, Any], metric: str) -> tuple[Centre, ...]:
    """The ``[[depots]]`` array: centres of unique ids with positions (3 numbers on a grid, 2
    or 3 without one, all of one length); a given matrix has one centre's row."""
    if "depot" in top:
        raise ScenarioError(f"{check.source}: depots: give one [depot] or an array of "
                            "[[depots]], not both")
    raw = check.array(top["depots"], "depots")
    if not raw:
        raise check.fail("depots", "at least one centre is needed", raw)
    if metric == "matrix" and len(raw) > 1:
        raise check.fail("depots", "a given distances matrix has one centre (row 0); several "
                         "centres need positions (a grid, or metric = \"euclidean\")", raw)
    centres: list[Centre] = []
    for k, d in enumerate(raw):
        d = check.table(d, f"depots[{k}]", required=("id", "position"))
        cid = check.name(d["id"], f"depots[{k}].id")
        if cid in [c.id for c in centres]:
            raise check.fail(f"depots[{k}].id", "duplicate centre id", cid)
        length = 3 if metric == "grid" else len(centres[0].position) if centres else (2, 3)
        position = check.coordinates(d["position"], f"depots[{k}] ({cid}).position", length)
        centres.append(Centre(cid, np.asarray(position, dtype=float)))
    return tuple(centres)


def _read_fleet(check: DocumentChecks, value: Any, centres: tuple[str, ...]
                ) -> tuple[Fleet, tuple[UavType, ...]]:
    """The ``[fleet]`` table: its numbers, or ``[[fleet.types]]`` (then the :class:`Fleet` of
    the first type's numbers with every type's UAVs as its size)."""
    if not isinstance(value, dict) or "types" not in value:
        return check.fleet(value), ()
    check.table(value, "fleet", required=("types",))
    types = check.uav_types(value["types"], centres)
    first = types[0]
    return Fleet(size=sum(t.size for t in types), speed=first.speed,
                 cruise_limit=first.cruise_limit, hover_limit=first.hover_limit,
                 capacity=first.capacity), types


def _read_retired(check: DocumentChecks, value: Any) -> tuple[int, ...]:
    """``[timing] retired``: distinct point ids (whole numbers in [1, MAX_ID])."""
    ids = [int(check.number(x, f"timing.retired[{k}]", integer=True, minimum=1, maximum=MAX_ID))
           for k, x in enumerate(check.array(value, "timing.retired"))]
    for k, pid in enumerate(ids):
        if pid in ids[:k]:
            raise check.fail(f"timing.retired[{k}]", "duplicate id", pid)
    return tuple(ids)


def _read_points(check: DocumentChecks, value: Any, depot: list[float] | None,
                 type_names: tuple[str, ...]) -> tuple[list, ...]:
    """``(ids, positions, windows, tolerances, service, load, types)`` of the points, in file
    order (a load None where a point gives none, types None where it allows any). Points have
    positions of the depot's length exactly when the depot has one."""
    raw_points = check.array(value, "points")
    if not raw_points:
        raise ScenarioError(f"{check.source}: points: at least one inspection point is needed")
    ids, positions, windows, tolerances, service, load, allowed = [], [], [], [], [], [], []
    seen: dict[int, int] = {}
    for k, p in enumerate(raw_points):
        field = f"points[{k}]"
        if depot is None and isinstance(p, dict) and "position" in p:
            raise ScenarioError(f"{check.source}: {field}.position: the depot has no position, "
                                "so no point may have one (give every node a position, or none)")
        p = check.table(p, field, required=("id", "window", "service")
                        + (() if depot is None else ("position",)),
                        optional=("tolerance", "load", "types"))
        pid = int(check.number(p["id"], f"{field}.id", integer=True, minimum=1, maximum=MAX_ID))
        if pid in seen:
            raise ScenarioError(
                f"{check.source}: {field}.id: duplicate id {pid} (also points[{seen[pid]}])"
            )
        seen[pid] = k
        field = f"points[{k}] (id {pid})"
        window = check.vector(p["window"], f"{field}.window", 2, minimum=0.0)
        tolerance = check.vector(p.get("tolerance", window), f"{field}.tolerance", 2, minimum=0.0)
        check_windows(check.source, field, window, tolerance)
        ids.append(pid)
        if depot is not None:
            positions.append(check.coordinates(p["position"], f"{field}.position", len(depot)))
        windows.append(window)
        tolerances.append(tolerance)
        service.append(check.number(p["service"], f"{field}.service", minimum=0.0))
        load.append(check.number(p["load"], f"{field}.load", minimum=0.0, maximum=MAX_LOAD)
                    if "load" in p else None)
        allowed.append(_allowed_types(check, p, f"{field}.types", type_names))
    return ids, positions, windows, tolerances, service, load, allowed


def _allowed_types(check: DocumentChecks, point: dict[str, Any], field: str,
                   type_names: tuple[str, ...]) -> tuple[str, ...] | None:
    """A point's ``types``: names of the fleet's UAV types, at least one, none twice (None
    when the point gives none)."""
    if "types" not in point:
        return None
    if not type_names:
        raise check.fail(field, "the fleet has no [[fleet.types]] to name", point["types"])
    names = check.array(point["types"], field)
    if not names:
        raise check.fail(field, "name at least one UAV type (or leave types out)", names)
    for k, name in enumerate(names):
        check.choice(name, f"{field}[{k}]", type_names)
    if len(set(names)) < len(names):
        raise check.fail(field, "names a type twice", names)
    return tuple(names)


def scenario_from_matrices(distances: Any, windows: Any, service: Any, *,
                           fleet: Mapping[str, float] | Fleet, costs: Mapping[str, float] | Costs,
                           tolerances: Any = None, positions: Any = None, ids: Any = None,
                           load: Any = None, policy: str = "wait", name: str = "matrices"
                           ) -> Scenario:
    """A scenario given by its distance matrix, without a grid (as PyVRP or OR-Tools take one).

    Travel time is distance / ``fleet["speed"]``: a separate duration matrix is not supported.
    The values, units and defaults are those of the scenario document (docs/scenarios.md); the
    scenario solves and evaluates like any other, and :func:`jaxga.flight_map` returns the
    matrix itself with straight legs between the positions.

    Args:
        distances: (n + 1, n + 1) metres; row and column 0 are the depot, then the points in
            the order of ``windows``. Finite, >= 0, zero on the diagonal; it may be asymmetric.
        windows: (n, 2) seconds, the agreed windows ``[s, e]``.
        service: (n,) seconds of inspection.
        fleet: the ``[fleet]`` keys ``size``, ``speed`` (m/s), ``cruise_limit`` and
            ``hover_limit`` (seconds), and optionally ``capacity``, as a mapping or a
            :class:`Fleet`.
        costs: the ``[costs]`` keys ``fixed``, ``flight_per_m``, ``hover_per_s``,
            ``early_per_s`` and ``late_per_s`` (yuan), as a mapping or a :class:`Costs`.
        tolerances: (n, 2) seconds, the maximum tolerance windows; default ``windows``.
        positions: (n + 1, 2) or (n + 1, 3) metres, the depot first; only for the route map.
        ids: (n,) point ids >= 1; default 1..n.
        load: (n,) each point's load (units of ``fleet["capacity"]``); default none.
        policy: ``"wait"`` (default), ``"no_wait"`` or ``"flexible"``.
        name: the scenario's name.

    Raises:
        ScenarioError: one line naming the argument or the entry (``distances[1][2]``,
            ``fleet.speed``, ``points[0] (id 1).window``) and the value.

    Examples:
        >>> s = scenario_from_matrices(
        ...     [[0, 30, 40], [30, 0, 50], [40, 50, 0]], windows=[[0, 100], [50, 200]],
        ...     service=[10, 10], fleet={"size": 2, "speed": 1.0, "cruise_limit": 900,
        ...     "hover_limit": 900}, costs={"fixed": 100, "flight_per_m": 0.002,
        ...     "hover_per_s": 0.001, "early_per_s": 0.167, "late_per_s": 16.7})
        >>> s.n, s.metric, float(s.distances[2, 1])
        (2, 'matrix', 50.0)
    """
    windows = _argument("windows", windows, (None, 2))
    n = len(windows)
    distances = _argument("distances", distances, (n + 1, n + 1))
    service = _argument("service", service, (n,))
    tolerances = windows if tolerances is None else _argument("tolerances", tolerances, (n, 2))
    ids = list(range(1, n + 1)) if ids is None else _argument("ids", ids, (n,))
    if positions is not None:
        positions = _argument("positions", positions, (n + 1, None))
    if load is not None:
        load = _argument("load", load, (n,))
    document = {
        "name": name,
        "distances": distances,
        **({} if positions is None else {"depot": {"position": positions[0]}}),
        "fleet": _table(fleet),
        "costs": _table(costs),
        "timing": {"policy": policy},
        "points": [
            {"id": ids[k], **({} if positions is None else {"position": positions[k + 1]}),
             "window": windows[k], "tolerance": tolerances[k], "service": service[k],
             **({} if load is None else {"load": load[k]})}
            for k in range(n)
        ],
    }
    return scenario_from_document(document, source=MATRIX_SOURCE)


def _argument(name: str, value: Any, shape: tuple[int | None, ...]) -> list:
    """An argument of :func:`scenario_from_matrices` of the given shape (None: any length), as
    nested lists of Python values for the document's checks."""
    try:
        array = np.asarray(value)
    except ValueError:  # a ragged nested list
        array = None
    if (array is None or array.ndim != len(shape)
            or any(want is not None and got != want for got, want in zip(array.shape, shape))):
        wanted = ", ".join("n" if s is None else str(s) for s in shape)
        got = "a ragged array" if array is None else f"shape {array.shape}"
        raise ScenarioError(f"{MATRIX_SOURCE}: {name}: expected shape ({wanted}"
                            f"{',' if len(shape) == 1 else ''}) (got {got})")
    return array.tolist()


def _table(value: Any) -> Any:
    """A :class:`Fleet` or :class:`Costs` (or a mapping) as its document table."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {k: v for k, v in dataclasses.asdict(value).items() if v is not None}
    return dict(value) if isinstance(value, Mapping) else value
