"""``jaxga solve``: the GA for one or more seeds in one batched call, or a recorded run
repeated with ``--from`` (docs/cli.md)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import ParameterError
from ..progress import Task
from ..report import plan_report, runs_table
from ..request import read_recorded
from ..solve import repeat, solve
from . import outputs
from .options import (EXIT_INFEASIBLE, flag, ga_parent, generations, output_parent, prepare_run,
                      progress, recorded_defaults, scenario_help, scenario_map, seeds,
                      variant_parent)


def add(sub) -> None:
    """The ``solve`` parser."""
    parser = sub.add_parser(
        "solve", parents=[output_parent(), variant_parent(), ga_parent()],
        help="plan routes with the hybrid genetic algorithm",
        description="Run the GA for one or more seeds in one batched, jit-compiled call and "
                    "print the best plan: routes, per-UAV distance, times and battery, the "
                    "cost split, violations, the generation of convergence, and compile and "
                    "run time. With --out, also write the plan (JSON), every run (CSV, JSON), "
                    "a route map, a convergence chart and a schedule chart (PNG).",
        epilog="Example: jaxga solve factory20 --seeds 10 --out results/factory20; then "
               "jaxga solve --from results/factory20/plan.json repeats that run exactly.",
    )
    parser.add_argument("scenario", metavar="SCENARIO", nargs="?", help=scenario_help())
    parser.add_argument("--from", dest="repeat", metavar="FILE",
                        help="repeat the run recorded in FILE (a plan.json or solve.json "
                             "written by solve --out or --json): same scenario, parameters, "
                             "seeds and GA options; give no SCENARIO nor GA options with it")
    parser.set_defaults(run=run, default_seeds=1)


def recorded_request(args) -> dict:
    """The request recorded in --from FILE, refusing arguments that would contradict it."""
    if args.scenario is not None:
        raise ParameterError(f"--from: repeats the recorded run; drop SCENARIO ({args.scenario!r})")
    changed = [dest for dest, default in recorded_defaults().items()
               if getattr(args, dest) != default]
    if changed:
        raise ParameterError("--from: repeats the recorded run; drop "
                             + ", ".join(flag(dest) for dest in changed))
    try:
        document = json.loads(Path(args.repeat).read_text())
    except OSError as exc:
        raise ParameterError(
            f"--from {args.repeat}: cannot be read: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise ParameterError(f"--from {args.repeat}: not JSON ({exc})") from None
    if not isinstance(document, dict) or "request" not in document:
        raise ParameterError(f"--from {args.repeat}: no 'request' record in it (write one with "
                             "jaxga solve --out or --json)")
    request = document["request"]
    source = request.get("scenario", {}).get("source") if isinstance(request, dict) else None
    if not isinstance(source, str):
        raise ParameterError(f"--from {args.repeat}: its request names no scenario source")
    return request


def _repeat(args):
    """Run the recorded request again."""
    request = recorded_request(args)
    checkpoint = outputs.prepare(args)
    scenario = read_recorded(request)
    runs = len(request.get("seeds", [])) or 1
    generations = int(request.get("generations", 0))
    with progress(args, f"solve {scenario.name}", [Task("", runs, generations)],
                  descent=bool(request.get("descend", True))) as task:
        return repeat(request, checkpoint=checkpoint, resume=args.resume,
                      flight_map=scenario_map(args, scenario), progress=task(""))


def _solve(args):
    """Check the arguments, then run the GA on SCENARIO."""
    if args.scenario is None:
        raise ParameterError(
            "solve: give a SCENARIO (a TOML file or a shipped name) or --from FILE")
    checked = prepare_run(args)
    tasks = [Task("", seeds(args), generations(args, args.variant))]
    with progress(args, f"solve {checked.scenario.name}", tasks, descent=args.descend) as task:
        return solve(checked.scenario, variant=args.variant, overrides=checked.overrides,
                     progress=task(""), **checked.options)


def run(args) -> int:
    """Solve (or repeat), write --out, print the runs and the best plan; exit 3 when the best
    plan may not be flown."""
    result = _repeat(args) if args.repeat else _solve(args)
    best = result.plan()
    written = outputs.write(args.out, outputs.write_solve, result)
    infeasible = (f"no feasible plan found: the best plan has {len(best.violations)} "
                  "violation(s): " + "; ".join(v.describe() for v in best.violations))
    if not best.feasible:
        print(f"warning: {infeasible}", file=sys.stderr)
    if args.json:
        print(json.dumps(result.to_json()))
        return 0 if best.feasible else EXIT_INFEASIBLE
    if not best.feasible:
        print(infeasible)
    print(runs_table(result))
    print()
    print(plan_report(best))
    flat = result.best_run()
    descent = f" over {result.stages} GA stages (fleet descent)" if result.stages > 1 else ""
    print(f"\nbest run: seed {result.runs()[flat]['seed']}, converged at generation "
          f"{int(result.converged_at.reshape(-1)[flat])} of {result.generations_done}{descent}; "
          f"compile {result.compile_s:.1f} s, run {result.run_s:.2f} s "
          f"({len(result.plans)} run(s) in one batched call)")
    if written:
        print(outputs.wrote(args.out, written))
    return 0 if best.feasible else EXIT_INFEASIBLE
