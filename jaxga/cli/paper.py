"""``jaxga paper`` and ``jaxga policies``: the studies of docs/reproducing-the-paper.md and
docs/policies.md, each written as a markdown report."""

from __future__ import annotations

import json

from .. import paper
from ..output import write_json, write_text
from ..params import SPLITS
from .options import progress
from .outputs import check_file, check_folder


def _study_options(parser, seeds: int, generations: int) -> None:
    """--seeds, --population and --generations of a study, with its defaults."""
    parser.add_argument("--seeds", type=int, default=seeds, metavar="N",
                        help=f"seeds per setting (default {seeds})")
    parser.add_argument("--population", type=int, default=300, metavar="N", help="default 300")
    parser.add_argument("--generations", type=int, default=generations, metavar="G",
                        help=f"default {generations}")


def add(sub) -> None:
    """The ``paper`` and ``policies`` parsers."""
    pa = sub.add_parser(
        "paper", help="reproduce the paper's Tables 5-9 and write the report",
        description="Run the paper's study on factory20 and factory20-open: Table 5 (the "
                    "three variants) and Tables 6-9 (speed, energy cost, penalty cost and "
                    "inspection time, one at a time, "
                    f"{paper.SWEEP_SETTINGS} settings in one batched call), and "
                    "write a markdown report with the paper's numbers beside ours, its charts, "
                    "and the numbers as JSON.",
    )
    _study_options(pa, seeds=10, generations=200)
    pa.add_argument("--out", default="docs/reproducing-the-paper.md", metavar="FILE.md",
                    help="the report (default docs/reproducing-the-paper.md); the numbers go "
                         "beside it as FILE.json and the charts into a figures/ folder beside it")
    pa.add_argument("--json", action="store_true", help="print the numbers as JSON on stdout")
    pa.add_argument("--quiet", action="store_true", help="no progress lines")
    pa.set_defaults(run=run_paper)

    po = sub.add_parser(
        "policies", help="compare the timing policies on the paper's settings",
        description="Run the sensitivity settings of Tables 6-9 under each timing policy "
                    "(wait, no_wait, flexible) on factory20 and factory20-open and write a "
                    "markdown comparison: per setting, the best plan's UAVs, distance, cost "
                    "and penalty under each policy.",
    )
    _study_options(po, seeds=2, generations=100)
    po.add_argument("--split", choices=SPLITS, default="optimal",
                    help="route splitting (default optimal: only it keeps the fleet descent's "
                         "capped fleet; greedy is faster)")
    po.add_argument("--out", default="docs/policies.md", metavar="FILE.md",
                    help="the report (default docs/policies.md)")
    po.add_argument("--quiet", action="store_true", help="no progress lines")
    po.set_defaults(run=run_policies)


def run_paper(args) -> int:
    """Run Tables 5-9, write the report, its numbers and its charts."""
    report = check_file("--out", args.out)
    numbers = check_file("--out", report.with_suffix(".json"))
    figures = check_folder("--out", report.parent / "figures")
    tasks = paper.reproduce_tasks(seeds=args.seeds, generations=args.generations)
    with progress(args, "paper", tasks, descent=False) as task:
        study = paper.reproduce(seeds=args.seeds, population=args.population,
                                generations=args.generations, figures=figures, progress=task)
    document = paper.study_json(study)
    write_text(report, paper.render(study, figures_link="figures"))
    write_json(numbers, document)
    if args.json:
        print(json.dumps(document))
    else:
        print(f"wrote {report}, {numbers} and {figures}/ "
              f"({study['wall_s']:.0f} s, {study['programs']} compiled programs)")
    return 0


def run_policies(args) -> int:
    """Run the policy study and write its report."""
    report = check_file("--out", args.out)
    tasks = paper.policy_tasks(seeds=args.seeds, generations=args.generations)
    with progress(args, "policies", tasks, descent=True) as task:
        study = paper.policy_study(seeds=args.seeds, population=args.population,
                                   generations=args.generations, split=args.split,
                                   progress=task)
    write_text(report, paper.render_policies(study))
    print(f"wrote {args.out} ({study['wall_s']:.0f} s)")
    return 0
