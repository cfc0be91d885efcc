"""``jaxga sweep``: parameter settings x seeds in one batched call, summarised per setting."""

from __future__ import annotations

import json
import sys

from ..progress import Task
from ..report import sweep_table
from ..sweep import MODES, sweep, sweep_settings
from . import outputs
from .options import (EXIT_INFEASIBLE, check_ga, ga_parent, generations, parse_param, parse_sets,
                      progress, read_scenario, scenario_map, scenario_parent, seeds, solve_options, variant_parent,
                      warn_findings)


def add(sub) -> None:
    """The ``sweep`` parser."""
    parser = sub.add_parser(
        "sweep", parents=[scenario_parent(), variant_parent(), ga_parent()],
        help="sensitivity sweep in one batched call",
        description="Vary parameters (one at a time around the scenario's values, or over the "
                    "full grid), run every setting for every seed in one batched call, and "
                    "print a summary per setting: mean, std, best and worst cost, UAV counts. "
                    "With --out, also write sweep.json, runs.csv, summary.csv and one chart "
                    "per parameter (cost, distance and UAVs against the parameter).",
        epilog="Example (the paper's Tables 6 and 9): jaxga sweep factory20 --param "
               "speed=0.5,0.8,1.5,3 --param service=30,40,55,60 --seeds 10 --out results/sweep",
    )
    parser.add_argument("--param", action="append", default=[], metavar="NAME=V1,V2,...",
                        required=True,
                        help="a parameter and its values (repeat for several); energy_scale "
                             "and penalty_scale are factors (0.5 is -50 %%); with several UAV "
                             "types, a type's own as NAME@TYPE, e.g. speed@quad-l=1.2,2.4")
    parser.add_argument("--mode", choices=MODES, default="one-at-a-time",
                        help="vary each parameter alone (default) or run the full product")
    parser.set_defaults(run=run, default_seeds=10)


def run(args) -> int:
    """Sweep, write --out, print the summary per setting; exit 3 when some setting has no
    feasible plan."""
    scenario = read_scenario(args)
    values = dict(parse_param(p) for p in args.param)
    base = parse_sets(args.set)
    settings = sweep_settings(values, args.mode, base)
    check_ga(args, scenario, settings, base)
    checkpoint = outputs.prepare(args)
    fm = scenario_map(args, scenario)
    for setting in settings:
        warn_findings(scenario, setting, fm, prefix=f"setting {setting}: ")
    tasks = [Task("", len(settings) * seeds(args), generations(args, args.variant))]
    with progress(args, f"sweep {scenario.name}", tasks, descent=args.descend) as task:
        study = sweep(scenario, values, mode=args.mode, base=base, variant=args.variant,
                      progress=task(""), **solve_options(args, checkpoint, fm))
    written = outputs.write(args.out, outputs.write_sweep, study)
    infeasible = [s for s in study.settings() if s["summary"]["feasible_share"] == 0]
    for s in infeasible:
        print(f"warning: no feasible plan for setting {s['params']}", file=sys.stderr)
    if args.json:
        print(json.dumps(study.to_json()))
        return EXIT_INFEASIBLE if infeasible else 0
    if infeasible:
        print(f"warning: {len(infeasible)} setting(s) without a feasible plan")
    print(sweep_table(study))
    r = study.result
    print(f"\n{len(r.plans)} runs in one batched call: compile {r.compile_s:.1f} s, "
          f"run {r.run_s:.2f} s")
    if written:
        print(outputs.wrote(args.out, written))
    return EXIT_INFEASIBLE if infeasible else 0
