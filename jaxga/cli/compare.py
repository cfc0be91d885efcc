"""``jaxga compare``: GA variants side by side on the same seeds (the paper's Table 5)."""

from __future__ import annotations

import argparse
import json
import sys

from ..compare import compare
from ..params import VARIANTS
from ..progress import Task
from ..report import compare_table
from ..scenario import load_scenario
from . import outputs
from .options import (EXIT_INFEASIBLE, VARIANT_HELP, check_ga, ga_parent, parse_sets, progress,
                      scenario_map, scenario_parent, seeds, solve_options, warn_findings)


def variant_list(text: str) -> tuple[str, ...]:
    """The comma-separated variants of ``--variants``, each known and given once."""
    names = tuple(name.strip() for name in text.split(","))
    for name in names:
        if name not in VARIANTS:
            raise argparse.ArgumentTypeError(
                f"{text!r}: unknown variant {name!r} (choices: {', '.join(VARIANTS)})")
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise argparse.ArgumentTypeError(f"{text!r}: {', '.join(repeated)} given twice")
    return names


def add(sub) -> None:
    """The ``compare`` parser."""
    parser = sub.add_parser(
        "compare", parents=[scenario_parent(), ga_parent()],
        help="hybrid, aga and sga side by side (Table 5)",
        description="Solve with the GA variants on the same seeds and print, per variant, the "
                    "best run's convergence generation, UAVs, distance, cost, violations and "
                    "routes, with the median and worst cost over seeds. With --out, also write "
                    "compare.json and a chart of the convergence curves.",
        epilog="Example: jaxga compare factory20 --seeds 10 --out results/compare",
    )
    parser.add_argument("--variants", type=variant_list, default=VARIANTS, metavar="V1,V2,...",
                        help=f"the variants to run, in order (default {','.join(VARIANTS)}). "
                             f"{VARIANT_HELP}")
    parser.set_defaults(run=run, default_seeds=10)


def run(args) -> int:
    """Compare, write --out, print Table 5; exit 3 when some variant found no feasible plan."""
    scenario = load_scenario(args.scenario)
    overrides = parse_sets(args.set)
    check_ga(args, scenario, overrides)
    checkpoint = outputs.prepare(args)
    fm = scenario_map(args, scenario)
    warn_findings(scenario, overrides, fm)
    tasks = [Task(v, seeds(args), args.generations) for v in args.variants]
    with progress(args, f"compare {scenario.name}", tasks, descent=args.descend) as task:
        comparison = compare(scenario, variants=args.variants, params=overrides, progress=task,
                             **solve_options(args, checkpoint, fm))
    written = outputs.write(args.out, outputs.write_compare, comparison)
    infeasible = [r["variant"] for r in comparison.rows() if r["violations"]]
    for name in infeasible:
        print(f"warning: {name} found no feasible plan", file=sys.stderr)
    if args.json:
        print(json.dumps(comparison.to_json()))
        return EXIT_INFEASIBLE if infeasible else 0
    if infeasible:
        print(f"warning: no feasible plan from {', '.join(infeasible)}")
    print(compare_table(comparison))
    if written:
        print("\n" + outputs.wrote(args.out, written))
    return EXIT_INFEASIBLE if infeasible else 0
