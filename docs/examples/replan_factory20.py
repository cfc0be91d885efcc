"""A day re-planned twice on factory20: a no-fly zone appears at 600 s, a UAV is lost at
700 s (docs/replan.md).

Run: ``python docs/examples/replan_factory20.py [OUT]`` (default ``docs/figures``). It
plans the morning, re-plans after each event, prints each step's fleet and plan, and writes
the route maps before and after each event as ``replan-*.png`` into OUT.
"""

from __future__ import annotations

import sys
from pathlib import Path

import jaxga
from jaxga.plots import route_map

ZONE = {"at": 600.0,  # a crane is set up over the middle of the plant: no flight there
        "obstacles": [{"kind": "no_fly", "min": [40.0, 55.0, 0.0], "max": [52.0, 70.0, 50.0]}]}


def main(out: Path) -> None:
    morning = jaxga.solve("factory20", seeds=4).plan()
    print(f"morning: {morning.uavs} UAVs, {morning.cost:.2f} yuan")
    route_map(morning, jaxga.load_scenario("factory20"), out / "replan-morning.png")

    noon = jaxga.replan(morning, ZONE, scenario="factory20")
    report(noon, out, "zone")
    # At 700 s the UAV of the noon plan's first route is lost: it flies home from there.
    evening = jaxga.replan(noon.plan, {"at": 700.0, "out_of_service": [1]},
                           scenario=noon.scenario)
    report(evening, out, "lost")


def report(done, out: Path, name: str) -> None:
    """Print a re-plan and draw its plans before and after."""
    print(f"\nat {done.at:g} s:")
    for u in done.fleet:
        print(f"  {u.label}: {u.status}, done {list(u.done)}, left {list(u.left)}")
    for note in done.notes:
        print(f"  note: {note}")
    print(f"  former plan continued: {done.former.cost:.2f} yuan"
          f"{'' if done.former.feasible else ' (infeasible)'}; new plan: "
          f"{done.plan.cost:.2f} yuan, {'feasible' if done.plan.feasible else 'INFEASIBLE'}; "
          f"routes {', '.join(done.changes)}")
    route_map(done.former, done.scenario, out / f"replan-{name}-before.png", done.flown)
    route_map(done.plan, done.scenario, out / f"replan-{name}-after.png", done.flown)


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/figures"))
