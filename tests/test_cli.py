"""The jaxga command: documents, tables, exit codes and one-line errors."""

from __future__ import annotations

import importlib.resources
import io
import json
import subprocess
import sys

import numpy as np
import pytest

import jaxga.paper
from jaxga import __version__
from jaxga.distances import octile
from tests.conftest import assert_chart
from jaxga.cli import compare as compare_command
from jaxga.cli import generate as generate_command
from jaxga.cli import main
from jaxga.cli import solve as solve_command
from jaxga.cli import sweep as sweep_command

PAPER = "0-2-16-6-3-4-13-0;0-14-5-11-19-7-18-8-10-17-0;0-15-12-9-20-1-0"


def run(capsys, *argv):
    """Run the command in-process; returns (exit code, stdout, stderr)."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_info_json_open_map_is_octile(capsys, open20):
    """info --json gives the ids and the factory20-open matrix, which equals the octile formula."""
    code, out, err = run(capsys, "info", "factory20-open", "--json")
    doc = json.loads(out)
    assert code == 0 and err == ""
    assert doc["name"] == "factory20-open" and doc["ids"] == list(range(21))
    cells = np.floor(open20.node_positions)
    np.testing.assert_allclose(doc["distances"], octile(cells[:, None] - cells[None]), atol=1e-9)


def test_info_table(capsys):
    """info prints the summary and the matrix."""
    code, out, _ = run(capsys, "info", "factory20")
    assert code == 0
    assert "5 building(s), 2 no-fly zone(s)" in out and "A* distances (m)" in out


def test_evaluate_json_is_the_plan_document(capsys):
    """evaluate --json prints the plan document of docs/cli.md."""
    code, out, _ = run(capsys, "evaluate", "factory20-open", "--routes", PAPER, "--json")
    plan = json.loads(out)
    assert code == 0
    assert set(plan) >= {"cost", "costs", "uavs", "distance", "feasible", "violations", "routes"}
    assert set(plan["costs"]) == {"fixed", "flight", "hover", "penalty"}
    route = plan["routes"][1]
    assert set(route) >= {"points", "distance", "flight_s", "hover_s", "battery", "schedule",
                          "depart", "return", "path"}
    assert set(route["schedule"][0]) >= {"point", "arrival", "start", "penalty"}
    assert plan["uavs"] == 3 and plan["feasible"] and abs(plan["distance"] - 750.1) < 0.05
    assert plan["cost"] == pytest.approx(sum(plan["costs"].values()))


def test_evaluate_table_and_override(capsys):
    """The table shows the routes and the cost split; --set changes the parameters."""
    code, out, _ = run(capsys, "evaluate", "factory20-open", "--routes", PAPER)
    assert code == 0 and "0-14-5-11-19-7-18-8-10-17-0" in out and "2.0 late" in out
    code, out, _ = run(capsys, "evaluate", "factory20-open", "--routes", PAPER, "--json",
                       "--set", "fixed=50")
    assert json.loads(out)["costs"]["fixed"] == 150.0


def test_infeasible_plan_exits_3_with_warning(capsys):
    """An infeasible plan is printed, warned about on stderr, and exits with 3."""
    code, out, err = run(capsys, "evaluate", "factory20-open", "--routes", "0-1-2-3-0", "--json")
    assert code == 3 and err.startswith("warning:")
    doc = json.loads(out)
    assert not doc["feasible"] and any(v["kind"] == "unvisited" for v in doc["violations"])


@pytest.mark.parametrize("argv,words", [
    (["evaluate", "factory20-open", "--routes", "0-1-99-0"], ["point 99"]),
    (["evaluate", "factory20-open", "--routes", "0-1-0", "--set", "speed=-1"], ["speed", "-1"]),
    (["evaluate", "factory20-open", "--routes", "0-1-0", "--set", "colour=3"], ["colour"]),
    (["evaluate", "factory20-open", "--routes", "0-1-0", "--set", "speed"], ["NAME=VALUE"]),
    (["evaluate", "factory20-open"], ["--routes"]),
    (["info", "no-such-factory"], ["no-such-factory"]),
    (["evaluate", "factory20-open", "--routes", "0-1-0", "--policy", "late"], ["--policy", "late"]),
    (["evaluate", "factory20-open", "--routes", "0-1-0", "--plan", "plan.json"],
     ["--plan", "--routes"]),
    (["compare", "factory20-open", "--variants", "hybrid,foo"],
     ["--variants", "'foo'", "hybrid, aga, sga"]),
    (["compare", "factory20-open", "--variants", "sga,sga"], ["--variants", "sga", "twice"]),
])
def test_errors_are_one_line(capsys, argv, words):
    """Bad input gives exit 2 and a single 'error:' line naming the culprit."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own checks exit from inside parse_args
        code = exc.code
    _, err = capsys.readouterr()
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1
    for word in words:
        assert word in err


@pytest.mark.parametrize("module", ["jaxga", "jaxga.cli"])
def test_python_dash_m_is_the_command(module):
    """`python -m jaxga` (and `python -m jaxga.cli`) is the jaxga command: --version prints
    the version; evaluate's --help explains --routes and --plan."""
    out = subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == f"jaxga {__version__}"
    help_text = subprocess.run([sys.executable, "-m", module, "evaluate", "--help"],
                               capture_output=True, text=True, check=True).stdout
    assert "--routes" in help_text and "--plan FILE" in help_text
    assert "reference evaluator" in help_text


GA_SMALL = ["--population", "30", "--generations", "8"]
SOLVE_SMALL = ["--variant", "hybrid", *GA_SMALL]


def test_solve_json_and_outputs(capsys, tmp_path):
    """solve --json prints its docs/cli.md document; --out writes the plan, runs and three PNGs."""
    out = tmp_path / "out"
    code, stdout, _ = run(capsys, "solve", "factory20-open", "--seeds", "3", *SOLVE_SMALL,
                          "--json", "--out", str(out))
    doc = json.loads(stdout)
    assert code == (0 if doc["best"]["feasible"] else 3)
    assert set(doc) >= {"best", "runs", "timing"} and len(doc["runs"]) == 3
    assert [r["seed"] for r in doc["runs"]] == [0, 1, 2]
    assert json.loads((out / "plan.json").read_text())["cost"] == doc["best"]["cost"]
    assert (out / "runs.csv").read_text().splitlines()[0].startswith("seed,")
    for name in ("route-map.png", "convergence.png", "schedule.png"):
        assert_chart(out / name)


def test_solve_table_and_infeasible_exit(capsys):
    """With one UAV for 20 points no plan is feasible: the first line says so with the
    violations, exit 3."""
    code, stdout, err = run(capsys, "solve", "factory20-open", "--seeds", "3", *SOLVE_SMALL,
                            "--set", "fleet=1")
    assert code == 3
    assert stdout.splitlines()[0].startswith("no feasible plan found: the best plan has ")
    assert "after its tolerance window" in stdout.splitlines()[0]
    assert err.startswith("warning:") and "after its tolerance window" in err
    assert "compile" in stdout and "converged at" in stdout


def test_solve_from_a_plan_repeats_the_run(capsys, tmp_path):
    """plan.json records the request; solve --from it gives the same runs and best plan, and
    refuses arguments that would contradict the record or a scenario changed since."""
    source = tmp_path / "mine.toml"
    source.write_text(importlib.resources.files("jaxga.scenarios")
                      .joinpath("factory20-open.toml").read_text())
    out = tmp_path / "run"
    code, _, _ = run(capsys, "solve", str(source), "--seeds", "3", *SOLVE_SMALL,
                     "--set", "speed=1.2", "--out", str(out), "--quiet")
    assert code == 0
    plan = json.loads((out / "plan.json").read_text())
    assert plan["request"]["jaxga"] == __version__ and plan["request"]["seeds"] == [0, 1, 2]
    assert plan["request"]["params"] == {"speed": 1.2}
    assert len(plan["request"]["scenario"]["fingerprint"]) == 64
    code, again, _ = run(capsys, "solve", "--from", str(out / "plan.json"), "--json")
    first = json.loads((out / "solve.json").read_text())
    assert code == 0 and json.loads(again)["runs"] == first["runs"]
    assert json.loads(again)["best"] == first["best"]
    code, _, err = run(capsys, "solve", "--from", str(out / "plan.json"), "--seeds", "2")
    assert code == 2 and "drop --seeds" in err
    source.write_text(source.read_text().replace("speed = 0.8", "speed = 0.9"))
    code, _, err = run(capsys, "solve", "--from", str(out / "plan.json"))
    assert code == 2 and "changed since the run" in err


def test_generate_writes_a_scenario_that_solves(capsys, tmp_path):
    """generate writes a loadable scenario whose comment gives a plan evaluate finds feasible;
    solve finds a feasible plan on it too."""
    path = tmp_path / "plant.toml"
    code, out, _ = run(capsys, "generate", "--points", "8", "--seed", "1", "--out", str(path),
                       "--json")
    doc = json.loads(out)
    assert code == 0 and doc["points"] == 8 and path.is_file()
    assert f"# known feasible plan: {doc['plan']}" in path.read_text().splitlines()[:6]
    for policy in ("wait", "no_wait", "flexible"):
        code, out, _ = run(capsys, "evaluate", str(path), "--routes", doc["plan"],
                           "--policy", policy, "--json")
        assert code == 0 and json.loads(out)["feasible"]
    code, out, _ = run(capsys, "solve", str(path), "--seeds", "2", *SOLVE_SMALL, "--json",
                       "--quiet")
    assert code == 0 and json.loads(out)["best"]["feasible"]




def _no_run(*args, **kwargs):
    raise AssertionError("a run started before --out was checked")


@pytest.mark.parametrize("argv", [
    ["solve", "factory20-open", "--out", "{file}"],
    ["solve", "factory20-open", "--out", "{file}/run"],
    ["sweep", "factory20-open", "--param", "speed=1,2", "--out", "{file}"],
    ["compare", "factory20-open", "--out", "{file}/run"],
    ["paper", "--out", "{file}/report.md"],
    ["policies", "--out", "{file}/policies.md"],
    ["generate", "--points", "5", "--out", "{file}/plant.toml"],
    ["generate", "--points", "5", "--out", "{folder}"],
])
def test_unusable_out_is_one_error_before_any_run(capsys, monkeypatch, tmp_path, argv):
    """An --out that is a file where a folder is needed (or a folder where a file is), or
    that cannot be made, is one error line naming --out and the path, exit 2, and no run."""
    for module, name in ((solve_command, "solve"), (sweep_command, "sweep"),
                         (compare_command, "compare"), (generate_command, "generate"),
                         (jaxga.paper, "reproduce"), (jaxga.paper, "policy_study")):
        monkeypatch.setattr(module, name, _no_run)
    taken = tmp_path / "taken.md"
    taken.write_text("a file\n")
    argv = [a.format(file=taken, folder=tmp_path) for a in argv]
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith(f"error: --out {argv[-1]}") and err.count("\n") == 1
    assert str(taken) in err or str(tmp_path) in err


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """The --out folder of a small solve on factory20-open."""
    out = tmp_path_factory.mktemp("solved")
    main(["solve", "factory20-open", "--seeds", "3", *SOLVE_SMALL, "--out", str(out), "--quiet",
          "--json"])
    return out


@pytest.mark.parametrize("name", ["plan.json", "solve.json"])
def test_evaluate_plan_scores_the_routes_of_a_plan_file(capsys, solved, name):
    """evaluate --plan FILE scores the best routes that solve --out wrote, as --routes would."""
    best = json.loads((solved / "plan.json").read_text())
    routes = ";".join("-".join(map(str, r["points"])) for r in best["routes"])
    code, by_routes, _ = run(capsys, "evaluate", "factory20-open", "--routes", routes, "--json")
    code_plan, by_plan, _ = run(capsys, "evaluate", "factory20-open", "--plan",
                                str(solved / name), "--json")
    assert code_plan == code == (0 if best["feasible"] else 3)
    assert json.loads(by_plan) == json.loads(by_routes)
    assert json.loads(by_plan)["cost"] == pytest.approx(best["cost"])


@pytest.mark.parametrize("content,words", [
    ('{"cost": 302.3}', ["'routes'", "not a plan"]),
    ('{"best": {"routes": [{"stops": [0, 1, 0]}]}}', ["route 1", "'points'"]),
    ("[1, 2", ["not JSON"]),
])
def test_evaluate_plan_refuses_a_file_that_is_no_plan(capsys, tmp_path, content, words):
    """A --plan file that is not a plan document is one error line naming the file and what
    it lacks, exit 2."""
    path = tmp_path / "notes.json"
    path.write_text(content)
    code, out, err = run(capsys, "evaluate", "factory20-open", "--plan", str(path))
    assert code == 2 and out == ""
    assert err.startswith(f"error: --plan {path}: ") and err.count("\n") == 1
    for word in words:
        assert word in err


def test_compare_variants_runs_those_in_order(capsys):
    """compare --variants sga,hybrid runs only those two, in that order (one UAV: no plan is
    feasible, exit 3; three seeds: the batch of the test of solve's table above)."""
    code, out, err = run(capsys, "compare", "factory20-open", "--variants", "sga,hybrid",
                         "--seeds", "3", *GA_SMALL, "--set", "fleet=1", "--json")
    assert code == 3 and "warning: sga found no feasible plan" in err
    assert list(json.loads(out)["variants"]) == ["sga", "hybrid"]


class Terminal(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self):
        return True


@pytest.mark.parametrize("extra,shown", [([], True), (["--json"], False), (["--quiet"], False)])
def test_progress_line_only_on_a_terminal_and_never_with_json(capsys, monkeypatch, extra, shown):
    """On a terminal, solve redraws one progress line on stderr (stage, generations, best
    cost, then the total time) before anything else it writes there; --json and --quiet draw
    none."""
    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    main(["solve", "factory20-open", "--seeds", "3", *SOLVE_SMALL, *extra])
    line, _, rest = terminal.getvalue().partition("\n")
    assert ("\rsolve factory20-open | GA 8/8 | best " in line) is shown
    assert ("\rsolve factory20-open | done in " in line) is shown
    assert "solve factory20-open" not in rest
