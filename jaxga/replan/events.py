"""What changes during the day: the events of a re-plan, read from a TOML document and
validated like scenarios (docs/replan.md, "Events").

Each failure is one :class:`~jaxga.errors.ScenarioError` line naming the events file, the
field and the value. The checks that need the plan and its scenario (ids that exist, routes
of the plan, windows inside tolerances) are made where the events are applied
(:mod:`jaxga.replan.residual`).
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import Any

from ..errors import ScenarioError
from ..grid import Obstacle
from ..validate import MAX_ID, DocumentChecks

CHANGES = ("window", "tolerance", "service")
"""What a ``[[changes]]`` entry may give a point besides its ``id``."""


@dataclasses.dataclass(frozen=True)
class Events:
    """What happens at ``at`` seconds (the plan's clock).

    Attributes:
        at: when the events happen, seconds.
        obstacles: new obstacles and no-fly zones (the tables of ``grid.obstacles``).
        points: new inspection points, as the ``[[points]]`` tables of a scenario.
        remove: ids of points no longer to inspect.
        changes: per point id, its new ``window``, ``tolerance`` or ``service``.
        out_of_service: routes of the plan (numbered from 1) whose UAV serves nothing more:
            it flies home from where it is.
        speed: a new cruise speed, m/s, of every UAV (None: unchanged).
        speeds: a new cruise speed per UAV type name.
    """

    at: float
    obstacles: tuple[Obstacle, ...] = ()
    points: tuple[dict[str, Any], ...] = ()
    remove: tuple[int, ...] = ()
    changes: dict[int, dict[str, Any]] = dataclasses.field(default_factory=dict)
    out_of_service: tuple[int, ...] = ()
    speed: float | None = None
    speeds: dict[str, float] = dataclasses.field(default_factory=dict)

    @property
    def empty(self) -> bool:
        """Whether nothing changes."""
        return not (self.obstacles or self.points or self.remove or self.changes
                    or self.out_of_service or self.speed is not None or self.speeds)


def read_events(path: str | Path) -> Events:
    """The events of the TOML file ``path``.

    Raises:
        ScenarioError: the file cannot be read, is not TOML, or a value is out of place.
    """
    try:
        document = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot be read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not TOML ({exc})") from None
    return events_from_document(document, source=str(path))


def events_from_document(document: dict[str, Any], *, source: str = "<memory>") -> Events:
    """Validate a TOML-shaped dictionary of events (docs/replan.md) and build :class:`Events`.

    Raises:
        ScenarioError: naming ``source``, the field and the value of the first problem found.
    """
    check = DocumentChecks(source)
    top = check.table(document, "", required=("at",),
                      optional=("obstacles", "points", "remove", "changes", "out_of_service",
                                "speed"))
    at = check.number(top["at"], "at", minimum=0.0)
    obstacles = tuple(check.obstacle(ob, f"obstacles[{k}]")
                      for k, ob in enumerate(check.array(top.get("obstacles", []), "obstacles")))
    points = tuple(check.table(p, f"points[{k}]", required=("id", "window", "service"),
                               optional=("position", "tolerance", "load", "types"))
                   for k, p in enumerate(check.array(top.get("points", []), "points")))
    changes: dict[int, dict[str, Any]] = {}
    for k, c in enumerate(check.array(top.get("changes", []), "changes")):
        c = check.table(c, f"changes[{k}]", required=("id",), optional=CHANGES)
        pid = _id(check, c["id"], f"changes[{k}].id")
        if pid in changes:
            raise check.fail(f"changes[{k}].id", "the point has an earlier entry", pid)
        if len(c) == 1:
            raise check.fail(f"changes[{k}]", f"give at least one of {', '.join(CHANGES)}", c)
        changes[pid] = {key: value for key, value in c.items() if key != "id"}
    speed, speeds = None, {}
    if "speed" in top:
        if isinstance(top["speed"], dict):
            speeds = {check.name(name, f"speed.{name}"): check.number(
                value, f"speed.{name}", positive=True) for name, value in top["speed"].items()}
        else:
            speed = check.number(top["speed"], "speed", positive=True)
    return Events(at=at, obstacles=obstacles, points=points,
                  remove=_ids(check, top.get("remove", []), "remove"),
                  changes=changes,
                  out_of_service=_ids(check, top.get("out_of_service", []), "out_of_service"),
                  speed=speed, speeds=speeds)


def _id(check: DocumentChecks, value: Any, field: str) -> int:
    return int(check.number(value, field, integer=True, minimum=1, maximum=MAX_ID))


def _ids(check: DocumentChecks, value: Any, field: str) -> tuple[int, ...]:
    """An array of whole numbers >= 1, none twice."""
    ids = [_id(check, x, f"{field}[{k}]") for k, x in enumerate(check.array(value, field))]
    for k, x in enumerate(ids):
        if x in ids[:k]:
            raise check.fail(f"{field}[{k}]", "named twice", x)
    return tuple(ids)
