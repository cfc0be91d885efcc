"""The options several commands share, and how they become the library's arguments.

One table per option group (the GA options, the options that run a command, the variant),
so the ``--from`` check of ``solve`` derives from the tables the parser is built from; the
``--set``/``--param`` text forms; the progress line a command shows (docs/cli.md).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any, NamedTuple

from ..distances import flight_map
from ..diagnose import check_scenario
from ..fleets import unserved_points
from ..errors import ParameterError
from ..overrides import OVERRIDE_NAMES, with_overrides
from ..params import POLICIES, SPLITS, VARIANTS, params_from_scenario
from ..progress import Progress, ProgressDisplay, Task, wanted
from ..scenario import Scenario
from ..scenario_io import load_scenario, shipped_scenarios
from ..solomon import OBJECTIVES, ROUNDINGS, read_solomon
from ..vrplib_io import ROUNDINGS as VRPLIB_ROUNDINGS, read_vrplib
from ..request import DEFAULT_CHUNK, DESCENT_ATTEMPTS, MEMETIC_CHUNK, check, engine_options
from . import outputs
from .outputs import CHECKPOINT

EXIT_ERROR = 2
EXIT_INFEASIBLE = 3
VARIANT_HELP = ("hybrid: NNC seeds + adaptive rates; aga: random + adaptive; sga: random + fixed; "
                "memetic: hybrid + local search of every child (no fleet descent needed)")

ProgressFactory = Callable[[str], Callable[[Progress], None] | None]


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one ``error:`` line and exit code 2, and whose
    options are spelled in full: no abbreviations, so that an option added later never
    makes a command line ambiguous, and a value that reads as an option (``--population
    --s``) is a missing value of the option it follows."""

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **{"allow_abbrev": False, **kwargs})

    def error(self, message: str):  # noqa: D401 - argparse's name
        self.exit(EXIT_ERROR, f"error: {message} (see '{self.prog} --help')\n")


class Option(NamedTuple):
    """One command-line option: its flags and the keyword arguments of ``add_argument``."""

    flags: tuple[str, ...]
    kwargs: dict[str, Any]


def _option(*flags: str, **kwargs: Any) -> Option:
    return Option(flags, kwargs)


# The options a solve request records (docs/cli.md, "GA options"): `solve --from` refuses them.
GA_OPTIONS = (
    _option("--seeds", type=int, metavar="N",
            help="runs per setting, seeds K .. K+N-1 (default 1; sweep and compare: 10)"),
    _option("--seed-start", type=int, default=0, metavar="K", help="first seed (default 0)"),
    _option("--generations", type=int, metavar="G",
            help="generations per run (default 200; memetic: 50)"),
    _option("--population", type=int, metavar="N",
            help="individuals per run (default 300; memetic: 16 educated ones)"),
    _option("--split", choices=SPLITS, default="optimal",
            help="route splitting of a giant tour (default optimal)"),
    _option("--policy", choices=POLICIES, help="timing policy (default: the scenario's)"),
    _option("--set", action="append", default=[], metavar="NAME=VALUE",
            help=f"override a parameter for every run; names: {', '.join(OVERRIDE_NAMES)} "
                 "(with several UAV types, a type's own as NAME@TYPE, e.g. speed@quad-l)"),
    _option("--time-limit", type=float, metavar="SECONDS",
            help="stop after the chunk of generations in which this much GA time passed"),
    _option("--patience", type=int, metavar="G",
            help="stop each run once its best has not improved for G generations; a GA "
                 "stage ends once every run has (default: none; memetic: 10)"),
    _option("--no-descend", dest="descend", action="store_false",
            help="run the paper's GA alone, without the fleet-descent stages (by default, a "
                 "run whose best plan uses K UAVs is run again with the fleet capped at K-1, "
                 "kept if feasible and cheaper)"),
    _option("--descent-attempts", type=int, default=DESCENT_ATTEMPTS, metavar="A",
            help="fleet-descent stages in a row, each from a fresh population, that may find "
                 f"no better plan before a run keeps the one it has (default {DESCENT_ATTEMPTS})"),
)
# How a command runs and where its results go: allowed with `solve --from`.
RUN_OPTIONS = (
    _option("--out", metavar="DIR",
            help=f"write results and charts into DIR; while running, DIR/{CHECKPOINT} holds "
                 f"all work done so far (rewritten after every chunk of generations: "
                 f"{DEFAULT_CHUNK} of the paper's variants, {MEMETIC_CHUNK} of memetic; "
                 "removed once the results are written)"),
    _option("--resume", action="store_true",
            help="go on from the checkpoint an interrupted run with the same arguments left "
                 "in --out DIR; nothing finished is computed again"),
    _option("--quiet", action="store_true", help="no progress line"),
)
VARIANT_OPTIONS = (
    _option("--variant", choices=VARIANTS, default="memetic",
            help=f"GA variant (default memetic). {VARIANT_HELP}"),
)


def _add(target, table: Sequence[Option]) -> None:
    for option in table:
        target.add_argument(*option.flags, **option.kwargs)


def scenario_help() -> str:
    """The help of a SCENARIO argument, naming the shipped scenarios."""
    return f"a scenario TOML file, or a shipped name ({', '.join(shipped_scenarios())})"


def output_parent() -> Parser:
    """``--json``, ``--no-cache`` and how SCENARIO is read, shared by the commands that read
    a scenario."""
    parent = Parser(add_help=False)
    parent.add_argument("--json", action="store_true",
                        help="print one JSON document on stdout instead of tables")
    parent.add_argument("--no-cache", action="store_true",
                        help="recompute the A* distances instead of reading the on-disk cache")
    group = parent.add_argument_group(
        "scenario format", "SCENARIO is a scenario TOML file unless --format says otherwise "
                           "(docs/solomon.md)")
    group.add_argument("--format", choices=("toml", "solomon", "vrplib"), default="toml",
                       help="toml (default); solomon: a Solomon VRPTW instance file; vrplib: "
                            "a VRPLIB CVRP or VRPTW file (CVRPLIB's)")
    group.add_argument("--customers", type=int, metavar="N",
                       help="solomon: keep the first N customers (the 25- and 50-customer "
                            "versions); default all")
    group.add_argument("--distances", choices=tuple(dict.fromkeys(ROUNDINGS + VRPLIB_ROUNDINGS)),
                       default="exact",
                       help="exact (double precision, default); solomon: truncated to one "
                            "decimal; vrplib: round to whole numbers (EUC_2D)")
    group.add_argument("--objective", choices=OBJECTIVES, default="hierarchical",
                       help="solomon, vrplib: hierarchical (fewest vehicles, then distance; "
                            "default) or distance")
    return parent


def read_scenario(args) -> Scenario:
    """SCENARIO, read as --format says."""
    if args.format == "solomon":
        return read_solomon(args.scenario, customers=args.customers, distances=args.distances,
                            objective=args.objective)
    if args.customers is not None:
        raise ParameterError("--customers: only for --format solomon")
    if args.format == "vrplib":
        return read_vrplib(args.scenario, distances=args.distances, objective=args.objective)
    changed = [name for name, default in (("distances", "exact"), ("objective", "hierarchical"))
               if getattr(args, name) != default]
    if changed:
        raise ParameterError(f"--{changed[0]}: only for --format solomon or vrplib")
    return load_scenario(args.scenario)


def scenario_parent() -> Parser:
    """The output options and a required SCENARIO."""
    parent = Parser(add_help=False, parents=[output_parent()])
    parent.add_argument("scenario", metavar="SCENARIO", help=scenario_help())
    return parent


def ga_parent() -> Parser:
    """The GA options group: the recorded options, then those that run the command."""
    parent = Parser(add_help=False)
    group = parent.add_argument_group("GA options")
    _add(group, GA_OPTIONS + RUN_OPTIONS)
    return parent


def variant_parent() -> Parser:
    """``--variant``."""
    parent = Parser(add_help=False)
    _add(parent, VARIANT_OPTIONS)
    return parent


def recorded_defaults() -> dict[str, Any]:
    """The default of every option a solve request records (the GA options and --variant)."""
    parent = Parser(add_help=False)
    _add(parent, GA_OPTIONS + VARIANT_OPTIONS)
    return vars(parent.parse_args([]))


def flag(dest: str) -> str:
    """The flag of the option stored as ``dest``."""
    for option in GA_OPTIONS + RUN_OPTIONS + VARIANT_OPTIONS:
        if option.kwargs.get("dest", option.flags[0].lstrip("-").replace("-", "_")) == dest:
            return option.flags[0]
    return "--" + dest.replace("_", "-")


def parse_set(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` of ``--set``."""
    name, sep, value = text.partition("=")
    if not sep:
        raise ParameterError(f"--set {text!r}: expected NAME=VALUE, e.g. speed=1.5")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise ParameterError(f"--set {text!r}: value {value!r} is not a number") from None


def parse_sets(texts: Sequence[str]) -> dict[str, float]:
    """Every ``--set`` as one mapping of overrides."""
    return dict(parse_set(text) for text in texts)


def parse_param(text: str) -> tuple[str, list[float]]:
    """``NAME=V1,V2,...`` of ``sweep --param``."""
    name, sep, values = text.partition("=")
    if not sep or not values.strip():
        raise ParameterError(f"--param {text!r}: expected NAME=V1,V2,..., e.g. speed=0.5,0.8")
    try:
        return name.strip(), [float(v) for v in values.split(",") if v.strip()]
    except ValueError:
        raise ParameterError(f"--param {text!r}: the values must be numbers") from None


def generations(args, variant: str) -> int:
    """--generations as given, else the variant's default."""
    return engine_options(variant, None, args.generations, None)[1]


def seeds(args) -> int:
    """--seeds as given, else the command's default."""
    return args.seeds if args.seeds is not None else args.default_seeds


def check_ga(args, scenario, params, base=None) -> None:
    """Check the GA options and parameters before anything is printed or run."""
    if base is not None:
        with_overrides(params_from_scenario(scenario), base, scenario.type_names)
    check(scenario, variant=getattr(args, "variant", "memetic"), seeds=seeds(args),
          seed_start=args.seed_start, overrides=params, population=args.population,
          generations=args.generations, split=args.split, policy=args.policy,
          time_limit=args.time_limit, patience=args.patience,
          descent_attempts=args.descent_attempts)


def scenario_map(args, scenario):
    """The scenario's flight map, from the on-disk cache unless --no-cache."""
    return flight_map(scenario, use_cache=not args.no_cache)


def warn_findings(scenario, overrides: dict, fm, prefix: str = "") -> None:
    """Print, before a GA run, what no plan can satisfy (the run goes on; it ends infeasible);
    for several centres or UAV types, which the checks do not model, the points that no UAV
    of the types they allow can serve."""
    if scenario.mixed:
        for point in unserved_points(scenario):
            print(f"warning: {prefix}point {point}: no UAV of the types it allows stands at "
                  "any centre", file=sys.stderr)
        return
    for finding in check_scenario(scenario, overrides, flight_map=fm):
        print(f"warning: {prefix}{finding}", file=sys.stderr)


def solve_options(args, checkpoint, fm) -> dict[str, Any]:
    """The keyword arguments of solve() that the GA options give (progress aside)."""
    return dict(checkpoint=checkpoint, resume=args.resume, seeds=seeds(args),
                seed_start=args.seed_start, population=args.population,
                generations=args.generations, split=args.split, policy=args.policy,
                time_limit=args.time_limit, patience=args.patience, descend=args.descend,
                descent_attempts=args.descent_attempts, flight_map=fm)


class Run(NamedTuple):
    """A checked run of SCENARIO with the GA options."""

    scenario: Scenario
    overrides: dict[str, float]   # --set
    options: dict[str, Any]       # solve()'s keyword arguments from the GA options


def prepare_run(args) -> Run:
    """Load SCENARIO and check the GA options, --set and --out, before any run; warn about
    what no plan can satisfy."""
    scenario = read_scenario(args)
    overrides = parse_sets(args.set)
    check_ga(args, scenario, overrides)
    checkpoint = outputs.prepare(args)
    fm = scenario_map(args, scenario)
    warn_findings(scenario, overrides, fm)
    return Run(scenario, overrides, solve_options(args, checkpoint, fm))


@contextlib.contextmanager
def progress(args, title: str, tasks: Sequence[Task], *,
             descent: bool) -> Iterator[ProgressFactory]:
    """A factory of progress callbacks by task label: the progress line of docs/cli.md on a
    terminal, nothing with --quiet or --json or when stderr is not a terminal."""
    if not wanted(args.quiet or getattr(args, "json", False)):
        yield lambda label="": None
        return
    with ProgressDisplay(title, tasks, descent=descent) as display:
        yield display.task
