"""The ``jaxga`` command: argument parsing, terminal tables and ``--json`` documents (SPEC 9).

It holds no logic of its own: every command calls the library. Errors are printed as one line
starting ``error:`` with exit code 2; a plan that may not be flown is printed all the same,
with a ``warning:`` line on stderr and exit code 3.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from . import __version__, paper, plots
from ._devices import enable_compilation_cache
from .distances import flight_map
from .diagnose import check_scenario, fleet_lower_bound
from .errors import JaxgaError, ParameterError
from .evaluate import evaluate
from .generate import format_routes, generate, write_scenario
from .params import OVERRIDE_NAMES, POLICIES, SPLITS, VARIANTS, params_from_scenario, with_overrides
from .plan import Plan, parse_routes
from .compare import compare
from .output import write_csv, write_json, write_text
from .progress import ProgressLine
from .progress import wanted as progress_wanted
from .report import compare_table, distance_table, plan_report, runs_table, scenario_summary, sweep_table
from .scenario_io import load_scenario, shipped_scenarios
from .request import DEFAULT_CHUNK, DESCENT_ATTEMPTS, check
from .solve import repeat, solve
from .sweep import sweep, sweep_settings

VARIANT_HELP = "hybrid: NNC seeds + adaptive rates; aga: random + adaptive; sga: random + fixed"

CHECKPOINT = "checkpoint.npz"
EXIT_ERROR = 2
EXIT_INFEASIBLE = 3


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one ``error:`` line and exit code 2."""

    def error(self, message: str):  # noqa: D401 - argparse's name
        self.exit(EXIT_ERROR, f"error: {message} (see '{self.prog} --help')\n")


def _parse_set(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep:
        raise ParameterError(f"--set {text!r}: expected NAME=VALUE, e.g. speed=1.5")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise ParameterError(f"--set {text!r}: value {value!r} is not a number") from None


def build_parser() -> argparse.ArgumentParser:
    """The parser of the ``jaxga`` command and its subcommands."""
    scenarios = ", ".join(shipped_scenarios())
    parser = _Parser(
        prog="jaxga",
        description=(
            "Plan UAV safety-inspection routes in a factory: fuzzy time windows, 3D A* "
            "distances around obstacles, and a hybrid genetic algorithm run as one batched "
            "JAX program."
        ),
        epilog=f"Shipped scenarios: {scenarios}. A scenario is named by path or shipped name.",
    )
    parser.add_argument("--version", action="version", version=f"jaxga {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    scenario_help = f"a scenario TOML file, or a shipped name ({scenarios})"
    outputs = _Parser(add_help=False)
    outputs.add_argument("--json", action="store_true",
                        help="print one JSON document on stdout instead of tables")
    outputs.add_argument("--no-cache", action="store_true",
                         help="recompute the A* distances instead of reading the on-disk cache")
    common = _Parser(add_help=False, parents=[outputs])
    common.add_argument("scenario", metavar="SCENARIO", help=scenario_help)

    info = sub.add_parser(
        "info", parents=[common], help="show a scenario and its A* distance matrix",
        description="Show the scenario's map, fleet, costs and points, and the A* distance "
                    "matrix between the depot and the points (metres).",
    )
    info.set_defaults(run=_info)

    ev = sub.add_parser(
        "evaluate", parents=[common], help="evaluate a route set with the reference evaluator",
        description="Schedule and cost a given route set with the NumPy reference evaluator: "
                    "per-UAV distance, times and battery, each inspection's start and "
                    "penalty, the cost split and every violated constraint.",
        epilog='Example: jaxga evaluate factory20-open --routes "0-2-16-6-3-4-13-0;'
               '0-14-5-11-19-7-18-8-10-17-0;0-15-12-9-20-1-0"',
    )
    ev.add_argument("--routes", required=True, metavar="ROUTES",
                    help='routes by point id, ";" between UAVs, e.g. "0-2-16-0;0-14-5-0"')
    ev.add_argument("--policy", choices=POLICIES,
                    help="timing policy (default: the scenario's)")
    ev.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", type=str,
                    help=f"override a parameter; names: {', '.join(OVERRIDE_NAMES)}")
    ev.set_defaults(run=_evaluate)

    ga = _Parser(add_help=False)
    group = ga.add_argument_group("GA options")
    group.add_argument("--seeds", type=int, metavar="N",
                       help="runs per setting, seeds K .. K+N-1 (default 1; sweep and compare: 10)")
    group.add_argument("--seed-start", type=int, default=0, metavar="K", help="first seed (default 0)")
    group.add_argument("--generations", type=int, default=200, metavar="G",
                       help="generations per run (default 200)")
    group.add_argument("--population", type=int, default=300, metavar="N",
                       help="individuals per run (default 300)")
    group.add_argument("--split", choices=SPLITS, default="optimal",
                       help="route splitting of a giant tour (default optimal)")
    group.add_argument("--policy", choices=POLICIES, help="timing policy (default: the scenario's)")
    group.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                       help=f"override a parameter for every run; names: {', '.join(OVERRIDE_NAMES)}")
    group.add_argument("--time-limit", type=float, metavar="SECONDS",
                       help="stop after the chunk of generations in which this much GA time passed")
    group.add_argument("--patience", type=int, metavar="G",
                       help="stop once no run's best improved for G generations")
    group.add_argument("--no-descend", dest="descend", action="store_false",
                       help="run the paper's GA alone, without the fleet-descent stages "
                            "(by default, a run whose best plan uses K UAVs is run again with "
                            "the fleet capped at K-1, kept if feasible and cheaper)")
    group.add_argument("--descent-attempts", type=int, default=DESCENT_ATTEMPTS, metavar="A",
                       help="fleet-descent stages in a row, each from a fresh population, "
                            "that may find no better plan before a run keeps the one it has "
                            f"(default {DESCENT_ATTEMPTS})")
    group.add_argument("--out", metavar="DIR",
                       help="write results and charts into DIR; while running, DIR/"
                            f"{CHECKPOINT} holds all work done so far (rewritten after every "
                            f"chunk of {DEFAULT_CHUNK} generations, removed once the results "
                            "are written)")
    group.add_argument("--resume", action="store_true",
                       help="go on from the checkpoint an interrupted run with the same "
                            "arguments left in --out DIR; nothing finished is computed again")
    group.add_argument("--quiet", action="store_true", help="no progress line")
    variant = _Parser(add_help=False)
    variant.add_argument("--variant", choices=("hybrid", "aga", "sga"), default="hybrid",
                         help=f"GA variant (default hybrid). {VARIANT_HELP}")

    so = sub.add_parser(
        "solve", parents=[outputs, variant, ga], help="plan routes with the hybrid genetic algorithm",
        description="Run the GA for one or more seeds in one batched, jit-compiled call and "
                    "print the best plan: routes, per-UAV distance, times and battery, the "
                    "cost split, violations, the generation of convergence, and compile and "
                    "run time. With --out, also write the plan (JSON), every run (CSV, JSON), "
                    "a route map, a convergence chart and a schedule chart (PNG).",
        epilog="Example: jaxga solve factory20 --seeds 10 --out results/factory20; then "
               "jaxga solve --from results/factory20/plan.json repeats that run exactly.",
    )
    so.add_argument("scenario", metavar="SCENARIO", nargs="?", help=scenario_help)
    so.add_argument("--from", dest="repeat", metavar="FILE",
                    help="repeat the run recorded in FILE (a plan.json or solve.json written by "
                         "solve --out or --json): same scenario, parameters, seeds and GA "
                         "options; give no SCENARIO nor GA options with it")
    so.set_defaults(run=_solve, default_seeds=1)

    sw = sub.add_parser(
        "sweep", parents=[common, variant, ga], help="sensitivity sweep in one batched call",
        description="Vary parameters (one at a time around the scenario's values, or over the "
                    "full grid), run every setting for every seed in one batched call, and "
                    "print a summary per setting: mean, std, best and worst cost, UAV counts. "
                    "With --out, also write sweep.json, runs.csv, summary.csv and one chart "
                    "per parameter (cost, distance and UAVs against the parameter).",
        epilog="Example (the paper's Tables 6 and 9): jaxga sweep factory20 --param "
               "speed=0.5,0.8,1.5,3 --param service=30,40,55,60 --seeds 10 --out results/sweep",
    )
    sw.add_argument("--param", action="append", default=[], metavar="NAME=V1,V2,...",
                    required=True, help="a parameter and its values (repeat for several); "
                                        "energy_scale and penalty_scale are factors (0.5 is -50 %%)")
    sw.add_argument("--mode", choices=("one-at-a-time", "grid"), default="one-at-a-time",
                    help="vary each parameter alone (default) or run the full product")
    sw.set_defaults(run=_sweep, default_seeds=10)

    co = sub.add_parser(
        "compare", parents=[common, ga], help="hybrid, aga and sga side by side (Table 5)",
        description="Solve with the three GA variants on the same seeds and print, per "
                    "variant, the best run's convergence generation, UAVs, distance, cost, "
                    "violations and routes, with the median and worst cost over seeds. With "
                    "--out, also write compare.json and a chart of the convergence curves.",
        epilog="Example: jaxga compare factory20 --seeds 10 --out results/compare",
    )
    co.set_defaults(run=_compare, default_seeds=10)

    pa = sub.add_parser(
        "paper", help="reproduce the paper's Tables 5-9 and write the report",
        description="Run the paper's study on factory20 and factory20-open: Table 5 (the "
                    "three variants) and Tables 6-9 (speed, energy cost, penalty cost and "
                    "inspection time, one at a time, 16 settings in one batched call), and "
                    "write a markdown report with the paper's numbers beside ours, its charts, "
                    "and the numbers as JSON.",
    )
    pa.add_argument("--seeds", type=int, default=10, metavar="N", help="seeds per setting (default 10)")
    pa.add_argument("--population", type=int, default=300, metavar="N", help="default 300")
    pa.add_argument("--generations", type=int, default=200, metavar="G", help="default 200")
    pa.add_argument("--out", default="docs/reproducing-the-paper.md", metavar="FILE.md",
                    help="the report (default docs/reproducing-the-paper.md); the numbers go "
                         "beside it as FILE.json and the charts into a figures/ folder beside it")
    pa.add_argument("--json", action="store_true", help="print the numbers as JSON on stdout")
    pa.add_argument("--quiet", action="store_true", help="no progress lines")
    pa.set_defaults(run=_paper)

    po = sub.add_parser(
        "policies", help="compare the timing policies on the paper's settings",
        description="Run the sensitivity settings of Tables 6-9 under each timing policy "
                    "(wait, no_wait, flexible) on factory20 and factory20-open and write a "
                    "markdown comparison: per setting, the best plan's UAVs, distance, cost "
                    "and penalty under each policy.",
    )
    po.add_argument("--seeds", type=int, default=2, metavar="N", help="seeds per setting (default 2)")
    po.add_argument("--population", type=int, default=300, metavar="N", help="default 300")
    po.add_argument("--generations", type=int, default=100, metavar="G", help="default 100")
    po.add_argument("--split", choices=SPLITS, default="optimal",
                    help="route splitting (default optimal: only it keeps the fleet descent's "
                         "capped fleet; greedy is faster)")
    po.add_argument("--out", default="docs/policies.md", metavar="FILE.md",
                    help="the report (default docs/policies.md)")
    po.add_argument("--quiet", action="store_true", help="no progress lines")
    po.set_defaults(run=_policies)

    ge = sub.add_parser(
        "generate", help="write a random factory scenario with a known feasible plan",
        description="Write a random but realistic factory scenario: halls, stacks and no-fly "
                    "zones on a 100 x 100 x 50 m grid, points on the ground, beside walls, on "
                    "roofs and around stacks, 30-60 s inspections, the paper's fleet and costs. "
                    "Its windows are built around a plan that is feasible under the policies "
                    "wait, no_wait and flexible; the file's leading comments give it. The same "
                    "seed gives the same file.",
        epilog="Example: jaxga generate --points 50 --seed 3 --out plant50.toml; then "
               'jaxga evaluate plant50.toml --routes "<the known feasible plan in its first '
               'lines>" or jaxga solve plant50.toml.',
    )
    ge.add_argument("--points", type=int, required=True, metavar="N", help="inspection points")
    ge.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    ge.add_argument("--out", required=True, metavar="FILE.toml",
                    help="scenario file to write (atomically)")
    ge.add_argument("--json", action="store_true",
                    help="print what was written as one JSON document")
    ge.set_defaults(run=_generate)
    return parser


def _generate(args) -> int:
    document, plan = generate(args.points, args.seed)
    path = write_scenario(args.out, document, plan,
                          comments=[f"jaxga generate --points {args.points} --seed {args.seed}"])
    summary = {"path": str(path), "name": document["name"], "points": args.points,
               "fleet": document["fleet"]["size"], "uavs": len(plan),
               "plan": format_routes(plan)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"wrote {path}: {args.points} points, fleet {summary['fleet']}; a feasible plan "
              f"with {len(plan)} UAVs: {summary['plan']}")
    return 0


def _policies(args) -> int:
    show = progress_wanted(args.quiet)
    study = paper.policy_study(
        seeds=args.seeds, population=args.population, generations=args.generations,
        split=args.split, progress=(lambda label: ProgressLine(16 * args.seeds, label)) if show else None)
    write_text(args.out, paper.render_policies(study))
    print(f"wrote {args.out} ({study['wall_s']:.0f} s)")
    return 0


def _paper(args) -> int:
    report = Path(args.out)
    figures = report.parent / "figures"
    show = progress_wanted(args.quiet)
    study = paper.reproduce(
        seeds=args.seeds, population=args.population, generations=args.generations,
        figures=figures, progress=(lambda label: ProgressLine(args.seeds, label)) if show else None)
    document = paper.study_json(study)
    write_text(report, paper.render(study, figures_link="figures"))
    write_json(report.with_suffix(".json"), document)
    if args.json:
        print(json.dumps(document))
    else:
        print(f"wrote {report}, {report.with_suffix('.json')} and {figures}/ "
              f"({study['wall_s']:.0f} s, {study['programs']} compiled programs)")
    return 0


def _info(args) -> int:
    scenario = load_scenario(args.scenario)
    fm = flight_map(scenario, use_cache=not args.no_cache)
    params = params_from_scenario(scenario)
    findings = check_scenario(scenario, flight_map=fm)
    bound = fleet_lower_bound(params, fm.distances)
    if args.json:
        doc = {**scenario.to_document(), "ids": scenario.node_ids.tolist(),
               "distances": fm.distances.tolist(), "fleet_lower_bound": bound,
               "findings": [{"point": f.point, "reason": f.reason} for f in findings]}
        print(json.dumps(doc))
    else:
        print(scenario_summary(scenario))
        print()
        print(distance_table(scenario.node_ids, fm.distances))
        print(f"\nfeasibility checks: any plan needs at least {bound} UAV(s) "
              f"({int(params.fleet)} available); "
              + ("no point is impossible to serve" if not findings else
                 f"{len(findings)} finding(s):\n" + "\n".join(f"  {f}" for f in findings)))
    return 0


def _warn_findings(scenario, overrides: dict, fm) -> None:
    """Print, before a GA run, what no plan can satisfy (the run goes on; it ends infeasible)."""
    for finding in check_scenario(scenario, overrides, flight_map=fm):
        print(f"warning: {finding}", file=sys.stderr)


def _evaluate(args) -> int:
    scenario = load_scenario(args.scenario)
    overrides = dict(_parse_set(s) for s in args.set)
    params = with_overrides(params_from_scenario(scenario), overrides)
    routes = parse_routes(args.routes)
    fm = flight_map(scenario, use_cache=not args.no_cache)
    plan = evaluate(scenario, routes, params=params, policy=args.policy, flight_map=fm)
    return _print_plan(plan, args.json)


def _seeds(args) -> int:
    """--seeds as given, else the command's default."""
    return args.seeds if args.seeds is not None else args.default_seeds


def _checkpoint(args) -> Path | None:
    """The checkpoint file of this command in --out, checked against --resume."""
    if args.resume and not args.out:
        raise ParameterError("--resume: needs --out DIR, the folder of the interrupted run")
    if not args.out:
        return None
    path = Path(args.out) / CHECKPOINT
    held = _checkpoints(args.out)
    if held and not args.resume:
        raise ParameterError(
            f"--out {args.out}: it holds {held[0].name}, the checkpoint of an unfinished run; "
            "add --resume to go on from it, or delete it to start afresh")
    return path


def _checkpoints(out) -> list[Path]:
    """The checkpoint files of a command in ``out``: one, or one per variant (compare)."""
    folder, stem = Path(out), Path(CHECKPOINT).stem
    names = [CHECKPOINT] + [f"{stem}-{v}.npz" for v in VARIANTS]
    return [folder / name for name in names if (folder / name).is_file()]


def _drop_checkpoints(args) -> None:
    """Remove the checkpoints in --out once the results are written there."""
    if args.out:
        for stale in _checkpoints(args.out):
            stale.unlink()


def _check(args, scenario, params, base=None) -> None:
    """Check the GA options and parameters before anything is printed or run."""
    if base is not None:
        with_overrides(params_from_scenario(scenario), base)
    check(scenario, variant=getattr(args, "variant", "hybrid"), seeds=_seeds(args),
          seed_start=args.seed_start, overrides=params, population=args.population,
          generations=args.generations, split=args.split, policy=args.policy,
          time_limit=args.time_limit, patience=args.patience,
          descent_attempts=args.descent_attempts)


def _solve_options(args, scenario, runs_per_seed: int = 1) -> dict:
    """The keyword arguments of solve() that the GA options give."""
    seeds = _seeds(args)
    show = progress_wanted(args.quiet)
    return dict(
        checkpoint=_checkpoint(args), resume=args.resume,
        seeds=seeds, seed_start=args.seed_start, population=args.population,
        generations=args.generations, split=args.split, policy=args.policy,
        time_limit=args.time_limit, patience=args.patience, descend=args.descend,
        descent_attempts=args.descent_attempts,
        flight_map=flight_map(scenario, use_cache=not args.no_cache),
        progress=ProgressLine(seeds * runs_per_seed, f"{args.command} {scenario.name}") if show else None,
    )


GA_DESTS = ("seeds", "seed_start", "generations", "population", "split", "policy", "set",
            "time_limit", "patience", "descend", "descent_attempts", "variant")


def _recorded_request(args) -> dict:
    """The request recorded in --from FILE, refusing arguments that would contradict it."""
    if args.scenario is not None:
        raise ParameterError(f"--from: repeats the recorded run; drop SCENARIO ({args.scenario!r})")
    defaults = build_parser().parse_args(["solve", "x"])
    changed = [d for d in GA_DESTS if getattr(args, d) != getattr(defaults, d)]
    if changed:
        names = ", ".join("--" + d.replace("_", "-") for d in changed)
        raise ParameterError(f"--from: repeats the recorded run; drop {names}")
    try:
        document = json.loads(Path(args.repeat).read_text())
    except OSError as exc:
        raise ParameterError(f"--from {args.repeat}: cannot be read: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise ParameterError(f"--from {args.repeat}: not JSON ({exc})") from None
    if not isinstance(document, dict) or "request" not in document:
        raise ParameterError(f"--from {args.repeat}: no 'request' record in it (write one with "
                             "jaxga solve --out or --json)")
    return document["request"]


def _solve(args) -> int:
    if args.repeat:
        request = _recorded_request(args)
        source = request.get("scenario", {}).get("source") if isinstance(request, dict) else None
        if not isinstance(source, str):
            raise ParameterError(f"--from {args.repeat}: its request names no scenario source")
        scenario = load_scenario(source)
        args.seeds = len(request.get("seeds", [])) or None
        options = {k: v for k, v in _solve_options(args, scenario).items()
                   if k in ("checkpoint", "resume", "flight_map", "progress")}
        result = repeat(request, **options)
    else:
        if args.scenario is None:
            raise ParameterError("solve: give a SCENARIO (a TOML file or a shipped name) or --from FILE")
        scenario = load_scenario(args.scenario)
        overrides = dict(_parse_set(s) for s in args.set)
        _check(args, scenario, overrides)
        options = _solve_options(args, scenario)
        _warn_findings(scenario, overrides, options["flight_map"])
        result = solve(scenario, variant=args.variant, overrides=overrides, **options)
    best = result.plan()
    if args.out:
        _write_solve_outputs(result, best, Path(args.out))
        _drop_checkpoints(args)
    infeasible = (f"no feasible plan found: the best plan has {len(best.violations)} "
                  "violation(s): " + "; ".join(v.describe() for v in best.violations))
    if not best.feasible:
        print(f"warning: {infeasible}", file=sys.stderr)
    if args.json:
        print(json.dumps(result.to_json()))
    else:
        if not best.feasible:
            print(infeasible)
        print(runs_table(result))
        print()
        print(plan_report(best))
        flat = result.best_run()
        print(f"\nbest run: seed {result.runs()[flat]['seed']}, converged at generation "
              f"{int(result.converged_at.reshape(-1)[flat])} of {result.generations_done}"
              + (f" over {result.stages} GA stages (fleet descent)" if result.stages > 1 else "")
              + "; "
              f"compile {result.compile_s:.1f} s, run {result.run_s:.2f} s "
              f"({len(result.plans)} run(s) in one batched call)")
        if args.out:
            print(f"wrote {args.out}/: plan.json, solve.json, runs.csv, route-map.png, "
                  "convergence.png, schedule.png")
    return 0 if best.feasible else EXIT_INFEASIBLE


def _parse_param(text: str) -> tuple[str, list[float]]:
    name, sep, values = text.partition("=")
    if not sep or not values.strip():
        raise ParameterError(f"--param {text!r}: expected NAME=V1,V2,..., e.g. speed=0.5,0.8")
    try:
        return name.strip(), [float(v) for v in values.split(",") if v.strip()]
    except ValueError:
        raise ParameterError(f"--param {text!r}: the values must be numbers") from None


def _sweep(args) -> int:
    scenario = load_scenario(args.scenario)
    values = dict(_parse_param(p) for p in args.param)
    base = dict(_parse_set(s) for s in args.set)
    settings = sweep_settings(values, args.mode, base)
    _check(args, scenario, settings, base)
    options = _solve_options(args, scenario, len(settings))
    for setting in settings:
        for finding in check_scenario(scenario, setting, flight_map=options["flight_map"]):
            print(f"warning: setting {setting}: {finding}", file=sys.stderr)
    study = sweep(scenario, values, mode=args.mode, base=base, variant=args.variant, **options)
    if args.out:
        out = Path(args.out)
        write_json(out / "sweep.json", study.to_json())
        write_csv(out / "runs.csv", study.records())
        write_csv(out / "summary.csv", study.summary_rows())
        for name in values:
            plots.sensitivity(study, name, out / f"sensitivity-{name}.png")
        _drop_checkpoints(args)
    infeasible = [s for s in study.settings() if s["summary"]["feasible_share"] == 0]
    for s in infeasible:
        print(f"warning: no feasible plan for setting {s['params']}", file=sys.stderr)
    if args.json:
        print(json.dumps(study.to_json()))
    else:
        if infeasible:
            print(f"warning: {len(infeasible)} setting(s) without a feasible plan")
        print(sweep_table(study))
        r = study.result
        print(f"\n{len(r.plans)} runs in one batched call: compile {r.compile_s:.1f} s, "
              f"run {r.run_s:.2f} s")
        if args.out:
            print(f"wrote {args.out}/: sweep.json, runs.csv, summary.csv, "
                  + ", ".join(f"sensitivity-{n}.png" for n in values))
    return EXIT_INFEASIBLE if infeasible else 0


def _compare(args) -> int:
    scenario = load_scenario(args.scenario)
    overrides = dict(_parse_set(s) for s in args.set)
    _check(args, scenario, overrides)
    options = _solve_options(args, scenario)
    _warn_findings(scenario, overrides, options["flight_map"])
    comparison = compare(scenario, overrides=overrides, **options)
    if args.out:
        out = Path(args.out)
        write_json(out / "compare.json", comparison.to_json())
        plots.variant_convergence(comparison, out / "convergence.png")
        _drop_checkpoints(args)
    rows = comparison.rows()
    infeasible = [r["variant"] for r in rows if r["violations"]]
    for name in infeasible:
        print(f"warning: {name} found no feasible plan", file=sys.stderr)
    if args.json:
        print(json.dumps(comparison.to_json()))
    else:
        if infeasible:
            print(f"warning: no feasible plan from {', '.join(infeasible)}")
        print(compare_table(comparison))
        if args.out:
            print(f"\nwrote {args.out}/: compare.json, convergence.png")
    return EXIT_INFEASIBLE if infeasible else 0


def _write_solve_outputs(result, best: Plan, out: Path) -> None:
    write_json(out / "plan.json", {**best.to_dict(), "request": result.request})
    write_json(out / "solve.json", result.to_json())
    write_csv(out / "runs.csv", result.runs())
    plots.route_map(best, result.scenario, out / "route-map.png")
    plots.convergence(result.best_history.reshape(-1, result.best_history.shape[-1]),
                      result.mean_history.reshape(-1, result.mean_history.shape[-1]),
                      out / "convergence.png", stages=result.stages,
                      title=f"{result.scenario.name}, {result.variant}: "
                            f"{len(result.plans)} run(s), best {best.cost:.2f} yuan")
    plots.schedule_chart(best, out / "schedule.png")


def _print_plan(plan: Plan, as_json: bool) -> int:
    if not plan.feasible:
        print(f"warning: the plan is infeasible: {len(plan.violations)} violation(s): "
              + "; ".join(v.describe() for v in plan.violations), file=sys.stderr)
    if as_json:
        print(json.dumps(plan.to_dict()))
    else:
        if not plan.feasible:
            print(f"warning: INFEASIBLE plan, {len(plan.violations)} violation(s)")
        print(plan_report(plan))
    return 0 if plan.feasible else EXIT_INFEASIBLE


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``jaxga`` command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_ERROR
    enable_compilation_cache()
    try:
        return args.run(args)
    except JaxgaError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except BrokenPipeError:  # the reader went away (e.g. `| head`): not an error of ours
        sys.stdout = open(os.devnull, "w")
        return 0
    except KeyboardInterrupt:
        kept = (f"; the work done so far is kept in {args.out}: run the same command with "
                "--resume to go on") if (hasattr(args, "resume") and args.out
                                         and _checkpoints(args.out)) else ""
        print(f"\nerror: interrupted{kept}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
