"""Sweeps and comparisons: settings, one batched call, summaries, exports."""

from __future__ import annotations

import json

import numpy as np
import pytest

from jaxga.cli import main
from jaxga.compare import compare
from jaxga.errors import ParameterError
from jaxga.params import PAPER_VARIANTS, VARIANTS
from jaxga.batch import lowering_count
from jaxga.stats import mean_ci, success_rate, summarise
from jaxga.sweep import sweep, sweep_settings

from tests.conftest import assert_chart

SMALL = dict(variant="hybrid", population=30, generations=8)


def test_settings_one_at_a_time_and_grid():
    """One-at-a-time gives one setting per value; grid the product; base applies to all."""
    values = {"speed": [0.5, 0.8, 1.5], "service": [30, 60]}
    assert len(sweep_settings(values)) == 5
    grid = sweep_settings(values, "grid", base={"fixed": 50.0})
    assert len(grid) == 6 and all(s["fixed"] == 50.0 for s in grid)
    assert {(s["speed"], s["service"]) for s in grid} == {(a, b) for a in (0.5, 0.8, 1.5)
                                                          for b in (30.0, 60.0)}
    with pytest.raises(ParameterError, match="spede"):
        sweep_settings({"spede": [1.0]})
    with pytest.raises(ParameterError, match="mode"):
        sweep_settings(values, "random")


@pytest.fixture(scope="module")
def paper_like(open20):
    """Four parameters x two values x two seeds, as one sweep."""
    values = {"speed": [0.5, 3.0], "energy_scale": [0.5, 3.0], "penalty_scale": [0.5, 3.0],
              "service": [30.0, 60.0]}
    return sweep(open20, values, seeds=2, **SMALL)


def test_sweep_is_one_program_and_summarises(paper_like, open20):
    """The sweep's 16 runs share one compiled program; a rerun with other values compiles
    nothing; each setting's summary matches its runs."""
    before = lowering_count()
    sweep(open20, {"speed": [0.6, 2.0], "energy_scale": [1.0, 2.0], "penalty_scale": [1.0, 2.0],
                   "service": [35.0, 45.0]}, seeds=[7, 8], **SMALL)
    assert lowering_count() == before
    doc = paper_like.to_json()
    assert len(doc["settings"]) == 8 and set(doc["timing"]) == {"compile_s", "run_s"}
    for setting in doc["settings"]:
        assert len(setting["params"]) == 1 and len(setting["runs"]) == 2
        costs = [r["cost"] for r in setting["runs"]]
        summary = setting["summary"]
        assert summary["mean_cost"] == pytest.approx(np.mean(costs))
        assert summary["best_cost"] == min(costs) and summary["worst_cost"] == max(costs)
        assert sum(summary["uavs"].values()) == 2
    slow, fast = doc["settings"][0], doc["settings"][1]
    assert slow["params"] == {"speed": 0.5} and fast["params"] == {"speed": 3.0}
    assert fast["summary"]["best_cost"] < slow["summary"]["best_cost"]
    assert len(paper_like.records()) == 16


def test_sweep_cli_writes_tables_and_charts(capsys, tmp_path):
    """jaxga sweep prints the document of docs/cli.md and writes CSV, JSON and one chart per parameter."""
    code = main(["sweep", "factory20-open", "--variant", "hybrid", "--param", "speed=0.5,3",
                 "--param",
                 "energy_scale=0.5,3", "--param", "penalty_scale=0.5,3", "--param",
                 "service=30,60", "--seeds", "2", "--population", "30", "--generations", "8",
                 "--json", "--out", str(tmp_path)])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and len(doc["settings"]) == 8
    assert set(doc["settings"][0]["summary"]) >= {"mean_cost", "std_cost", "best_cost",
                                                 "worst_cost", "uavs"}
    assert (tmp_path / "summary.csv").read_text().count("\n") == 9
    assert (tmp_path / "runs.csv").read_text().count("\n") == 17
    for name in ("speed", "energy_scale", "penalty_scale", "service"):
        assert_chart(tmp_path / f"sensitivity-{name}.png")


def test_sweep_cli_bad_param(capsys):
    """A bad --param is one error line."""
    assert main(["sweep", "factory20-open", "--param", "speed=fast"]) == 2
    assert capsys.readouterr().err.startswith("error: --param 'speed=fast'")


def test_compare_the_variants(capsys, tmp_path, open20):
    """compare runs the paper's variants on the same seeds; the CLI runs every variant by
    default, memetic beside the paper's three, and its table names them all."""
    # The sizes of compare()'s doctest: one compiled program serves both.
    c = compare(open20, seeds=4, variants=PAPER_VARIANTS, population=20, generations=4)
    rows = c.rows()
    assert [r["variant"] for r in rows] == ["hybrid", "aga", "sga"]
    for r in rows:
        assert r["cost"] <= r["median_cost"] <= r["worst_cost"]
    # The memetic program is the one test_memetic.test_cli_memetic compiles: one compilation.
    code = main(["compare", "factory20-open", "--seeds", "2", "--population", "6",
                 "--generations", "2", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    variants = json.loads((tmp_path / "compare.json").read_text())["variants"]
    assert list(variants) == list(VARIANTS)
    infeasible = any(v["summary"]["violations"] for v in variants.values())
    assert code == (3 if infeasible else 0)
    assert "memetic" in out and "sga" in out and "best routes" in out
    assert_chart(tmp_path / "convergence.png")


def test_statistics():
    """Confidence interval, success rate and the summary's keys."""
    mean, lo, hi = mean_ci([1.0, 2.0, 3.0, 4.0])
    assert mean == 2.5 and lo < 2.5 < hi and hi - 2.5 == pytest.approx(2.5 - lo)
    assert success_rate([302.3, 302.5, 402.4], 302.3) == pytest.approx(2 / 3)
    s = summarise([1.0, 3.0], [3, 4], [True, False])
    assert s["uavs"] == {"3": 1, "4": 1} and s["feasible_share"] == 0.5 and s["std_cost"] > 0
