"""Re-planning in flight: at a time of the plan's clock, apply what changed (new obstacles and
points, removed or changed points, UAVs out of service, a new speed) and re-optimise what is
left, warm-started from the current plan (docs/replan.md).

The state of every UAV at that time comes from the plan's own schedule
(:mod:`jaxga.replan.state`); the rest of the day is a scenario of its own whose UAVs in the
air fly on from where they are (:mod:`jaxga.replan.residual`); the memetic search solves it
from the current plan continued, and the better of the two plans is kept.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..distances import flight_map as scenario_flight_map
from ..errors import JaxgaError
from ..evaluate import evaluate, penalised_cost
from ..params import params_from_scenario
from ..plan import Plan, read_document, routes_from_plan, vehicles_from_plan
from ..progress import Progress
from ..request import read_recorded
from ..result import Result
from ..scenario import Scenario
from ..scenario_io import load_scenario
from ..solve import solve
from .events import Events, events_from_document, read_events
from .residual import Residual, residual
from .state import UavAt, fleet_at

__all__ = ["Events", "Replanned", "UavAt", "read_events", "replan"]


@dataclasses.dataclass(frozen=True)
class Replanned:
    """A re-plan.

    Attributes:
        at: the events' time, seconds.
        plan: the plan of the rest of the day, every UAV from where it is at ``at``.
        scenario: the rest of the day as a scenario (:class:`jaxga.replan.residual.Residual`).
        fleet: every route's UAV of the former plan at ``at``.
        changes: per route of ``plan``, ``kept`` (the former plan's rest of that route),
            ``changed`` or ``new`` (a UAV that had no route).
        notes: what a person should know (points no UAV can serve, UAVs leaving a no-fly
            zone or out of service).
        former: the former plan's rest as the evaluator flies it after the events (the
            search's warm start).
        result: the search's result (None where nothing changed, so nothing was searched).
    """

    at: float
    plan: Plan
    scenario: Scenario
    fleet: tuple[UavAt, ...]
    changes: tuple[str, ...]
    notes: tuple[str, ...]
    former: Plan
    result: Result | None

    @property
    def flown(self) -> list:
        """The waypoints each UAV of the former plan flew by ``at`` (metres, (k, d) each)."""
        return [u.flown for u in self.fleet if u.flown is not None]

    @property
    def kept_former(self) -> bool:
        """Whether the plan is the former plan's rest (the search found nothing better)."""
        return self.plan is self.former

    def to_json(self) -> dict[str, Any]:
        """The re-plan as a JSON document (docs/replan.md, "Outputs")."""
        return {
            "at": self.at,
            "fleet": [{**{k: v for k, v in dataclasses.asdict(u).items()
                          if k not in ("position", "flown")},
                       **{k: None if getattr(u, k) is None else getattr(u, k).tolist()
                          for k in ("position", "flown")}} for u in self.fleet],
            "notes": list(self.notes),
            "changes": list(self.changes),
            "kept_former": self.kept_former,
            "plan": self.plan.to_dict(),
            "former": self.former.to_dict(),
            "scenario": self.scenario.to_document(),
        }


def replan(plan: Plan | Mapping[str, Any] | str | Path, events: Events | Mapping[str, Any]
           | str | Path, *, scenario: Scenario | str | None = None, seeds: int = 4,
           time_limit: float | None = 5.0, progress: Callable[[Progress], None] | None = None,
           use_cache: bool = True, **options: Any) -> Replanned:
    """Re-plan the rest of the day after ``events``.

    Args:
        plan: the current plan: a :class:`~jaxga.plan.Plan`, a plan document (as ``plan.json``
            holds it) or its path.
        events: :class:`Events`, an events document or the path of its TOML file
            (docs/replan.md).
        scenario: the plan's scenario (default: the one its document records).
        seeds, time_limit, progress, options: the search's, as :func:`jaxga.solve` takes
            them (the memetic variant).
        use_cache: read and write the distances in the on-disk cache (False: compute them).

    Returns:
        The :class:`Replanned`; with no event besides ``at``, the former plan's rest as it
        was, not searched.

    Raises:
        JaxgaError: the plan or the events are not valid (one line naming the field).
    """
    document = read_document(plan) if isinstance(plan, (str, Path)) else plan
    scenario = _scenario_of(document, scenario)
    if isinstance(events, (str, Path)):
        events = read_events(events)
    elif isinstance(events, Mapping):
        events = events_from_document(dict(events))
    fm = scenario_flight_map(scenario, use_cache=use_cache)
    former = _plan_of(document, scenario, fm)
    fleet = fleet_at(former, scenario, fm, events.at, params_from_scenario(scenario))
    left = residual(dataclasses.replace(scenario, policy=former.policy), fleet, events, fm,
                    use_cache=use_cache)
    left_fm = left.flight_map
    continued = _evaluated(left, left_fm)
    if events.empty:
        return Replanned(events.at, continued, left.scenario, left.fleet,
                         ("kept",) * len(continued.routes), left.notes, continued, None)
    result = solve(left.scenario, seeds=seeds, time_limit=time_limit, progress=progress,
                   flight_map=left_fm, initial=[[list(r) for _, r in left.continuation]],
                   **options)
    found = result.plan()
    params = params_from_scenario(left.scenario)
    keep = _rank(continued, left_fm, params) <= _rank(found, left_fm, params)
    best = continued if keep else found
    return Replanned(events.at, best, left.scenario, left.fleet, _changes(best, left),
                     left.notes, continued, result)


def _scenario_of(document, scenario) -> Scenario:
    """The plan's scenario: ``scenario`` (a Scenario, a path or a shipped name), else the
    one its document's request records. A plan made with overrides is refused."""
    request = document.get("request") if isinstance(document, Mapping) else None
    if request is not None and request.get("params"):
        raise JaxgaError(f"plan: made with parameter overrides {request['params']}; a re-plan "
                         "takes the scenario's own numbers (write them into the scenario)")
    if isinstance(scenario, Scenario):
        return scenario
    if scenario is not None:
        return load_scenario(scenario)
    if request is None:
        raise JaxgaError("plan: give its scenario (the plan document records none)")
    return read_recorded(request)


def _plan_of(document, scenario: Scenario, fm) -> Plan:
    """The plan as the evaluator schedules it (a document's routes and their UAVs)."""
    if isinstance(document, Plan):
        routes = [[p for p in r.points if p] for r in document.routes]
        vehicles = [r.vehicle for r in document.routes]
        policy = document.policy
    else:
        routes, vehicles = routes_from_plan(document, "plan"), vehicles_from_plan(document)
        policy = document.get("best", document).get("policy", scenario.policy)
    return evaluate(scenario, routes, vehicles=vehicles, policy=policy, flight_map=fm)


def _evaluated(left: Residual, fm) -> Plan:
    """The former plan continued, as the evaluator flies it in the residual scenario."""
    return evaluate(left.scenario, [list(r) for _, r in left.continuation],
                    vehicles=[v for v, _ in left.continuation], flight_map=fm)


def _rank(plan: Plan, fm, params) -> tuple[bool, float]:
    return (not plan.feasible, penalised_cost(plan, fm.distances, params))


def _changes(plan: Plan, left: Residual) -> tuple[str, ...]:
    """For each route of ``plan``: ``kept`` (a route of the former plan's rest, flown by the
    same UAV, or a UAV in the air flying home as it would have), ``new`` (a UAV on the
    ground beyond those of its centre and type with a route in the former plan's rest) or
    ``changed``."""
    former = Counter(left.continuation)
    before = Counter(v for v, _ in left.continuation if len(v) == 2)  # routes on the ground
    flying = {v for v, _ in left.continuation if len(v) > 2}
    centre, uav_type = left.scenario.centre_ids[0], left.scenario.type_names[0]
    routes = [((r.centre or centre, r.uav_type or uav_type) + r.vehicle[2:],
               tuple(p for p in r.points if p)) for r in plan.routes]
    out: list[str | None] = [None] * len(routes)
    for k, (vehicle, points) in enumerate(routes):  # first the routes kept as they were
        if former[vehicle, points] > 0 or (len(vehicle) > 2 and not points
                                           and vehicle not in flying):
            former[vehicle, points] -= 1
            before[vehicle] -= len(vehicle) == 2
            out[k] = "kept"
    for k, (vehicle, _) in enumerate(routes):
        if out[k] is None:
            out[k] = "changed" if len(vehicle) > 2 or before[vehicle] > 0 else "new"
            before[vehicle] -= len(vehicle) == 2
    return tuple(out)
