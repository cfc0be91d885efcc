"""``jaxga replan``: the rest of the day re-planned after events in flight (docs/replan.md)."""

from __future__ import annotations

import json
import sys

from .. import plots
from ..output import write_json, write_text
from ..progress import Task
from ..replan import Replanned, replan
from ..replan.state import route_labels
from ..request import engine_options
from ..report import format_table, plan_report
from ..toml_text import to_toml
from . import outputs
from .options import EXIT_INFEASIBLE, progress


def add(sub) -> None:
    """The ``replan`` parser."""
    parser = sub.add_parser(
        "replan", help="re-plan the rest of the day after events in flight",
        description="Take a plan and what happened at a time of its clock (new obstacles or "
                    "no-fly zones, points added, removed or changed, UAVs out of service, a "
                    "new speed: an EVENTS file, docs/replan.md), work out where every UAV is "
                    "then from the plan's schedule, and re-optimise the rest of the day from "
                    "there, warm-started from the current plan. Prints each UAV's state, the "
                    "new plan (routes of UAVs in the air start where they are) and what "
                    "changed. With --out, also writes the new plan, the rest of the day as a "
                    "scenario, and route maps before and after.",
        epilog="Example: jaxga solve factory20 --out morning; jaxga replan "
               "morning/plan.json events.toml --out noon; a re-plan's plan.json can be "
               "re-planned again.")
    parser.add_argument("plan", metavar="PLAN", help="a plan.json written by solve --out "
                        "(or by replan --out)")
    parser.add_argument("events", metavar="EVENTS", help="the events TOML file (docs/replan.md)")
    parser.add_argument("--scenario", metavar="SCENARIO",
                        help="the plan's scenario (default: the one its document records)")
    parser.add_argument("--seeds", type=int, default=4, metavar="N",
                        help="runs of the memetic search (default 4)")
    parser.add_argument("--time-limit", type=float, default=5.0, metavar="SECONDS",
                        help="seconds of search after compilation (default 5)")
    parser.add_argument("--out", metavar="DIR",
                        help="write plan.json, replan.json, scenario.toml (the rest of the "
                             "day), route-map.png and route-map-before.png into DIR")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON document on stdout instead of tables")
    parser.add_argument("--quiet", action="store_true", help="no progress display")
    parser.add_argument("--no-cache", action="store_true",
                        help="recompute the A* distances instead of reading the on-disk cache")
    parser.set_defaults(run=run)


def run(args) -> int:
    """Re-plan, print the state, the changes and the new plan, write --out; exit 3 when the
    new plan may not be flown."""
    out = outputs.check_folder("--out", args.out) if args.out else None
    tasks = [Task("", args.seeds, engine_options("memetic", None, None, None)[1])]
    with progress(args, "replan", tasks, descent=False) as task:
        done = replan(args.plan, args.events, scenario=args.scenario, seeds=args.seeds,
                      time_limit=args.time_limit, progress=task(""),
                      use_cache=not args.no_cache)
    written = _write(done, out) if out else []
    if not done.plan.feasible:
        print(f"warning: the new plan has {len(done.plan.violations)} violation(s): "
              + "; ".join(v.describe() for v in done.plan.violations), file=sys.stderr)
    if args.json:
        print(json.dumps(done.to_json()))
    else:
        print(_report(done))
        if written:
            print(outputs.wrote(out, written))
    return 0 if done.plan.feasible else EXIT_INFEASIBLE


def _report(done: Replanned) -> str:
    rows = [[u.label, u.status, "-" if u.position is None else
             "(" + ", ".join(f"{x:.1f}" for x in u.position) + ")", u.ready,
             f"{100 * u.battery_used:.1f} %", "-".join(map(str, u.done)) or "-",
             "-".join(map(str, u.left)) or "-"] for u in done.fleet]
    parts = [format_table(["uav", "state", "position (m)", "ready (s)", "battery used",
                           "done", "left"], rows, title=f"the fleet at {done.at:g} s")]
    parts += [f"note: {n}" for n in done.notes]
    if done.result is None:
        parts.append("no event besides the time: the plan stands as it was")
    else:
        parts.append(f"former plan continued: {done.former.cost:.2f} yuan"
                     + ("" if done.former.feasible else " (infeasible)")
                     + f"; the search ({len(done.result.plans)} run(s), "
                       f"{done.result.run_s:.2f} s): " + (
                         "nothing better, the former plan is kept" if done.kept_former
                         else f"{done.plan.cost:.2f} yuan"))
    labels = route_labels([r.uav for r in done.plan.routes])
    parts.append("routes: " + ", ".join(f"{label} {change}" for label, change
                                        in zip(labels, done.changes)))
    parts.append(plan_report(done.plan))
    return "\n\n".join(parts)


def _write(done: Replanned, out) -> list:
    scenario_file = out / "scenario.toml"
    written = [write_text(scenario_file, to_toml(done.scenario.to_document(), comments=(
        f"The rest of the day after the events at {done.at:g} s (jaxga replan).",)))]
    request = {"scenario": {"source": str(scenario_file.resolve()),
                            "fingerprint": done.scenario.fingerprint()}}
    summary = {"at": done.at, "notes": list(done.notes), "changes": list(done.changes)}
    written += [write_json(out / "plan.json", {**done.plan.to_dict(), "replan": summary,
                                               "request": request}),
                write_json(out / "replan.json", done.to_json())]
    if done.scenario.node_positions is not None:
        written += [plots.route_map(done.plan, done.scenario, out / "route-map.png",
                                    done.flown),
                    plots.route_map(done.former, done.scenario, out / "route-map-before.png",
                                    done.flown)]
    return written
