"""``jaxga compare``: GA variants side by side on the same seeds (the paper's Table 5)."""

from __future__ import annotations

import argparse
import json
import sys

from ..compare import compare
from ..params import VARIANTS
from ..progress import Task
from ..report import compare_table
from . import outputs
from .options import (EXIT_INFEASIBLE, VARIANT_HELP, ga_parent, generations, prepare_run, progress,
                      scenario_parent, seeds)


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
    parser.add_argument("--variants", "--variant", type=variant_list, default=VARIANTS,
                        metavar="V[,V...]",
                        help=f"the variants to run, in order (default {','.join(VARIANTS)}); "
                             f"--variant is the same option (--variant memetic runs memetic "
                             f"alone). {VARIANT_HELP}")
    parser.set_defaults(run=run, default_seeds=10)


def run(args) -> int:
    """Compare, write --out, print Table 5; exit 3 when some variant found no feasible plan."""
    checked = prepare_run(args)
    tasks = [Task(v, seeds(args), generations(args, v)) for v in args.variants]
    with progress(args, f"compare {checked.scenario.name}", tasks, descent=args.descend) as task:
        comparison = compare(checked.scenario, variants=args.variants, overrides=checked.overrides,
                             progress=task, **checked.options)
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
