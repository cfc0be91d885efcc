"""Shared fixtures: an isolated distance cache, the shipped scenarios and a tiny hand-made one."""

from __future__ import annotations

import copy
import dataclasses
import os

import numpy as np
import pytest

# Before JAX starts: the tests check results, not speed, so XLA's CPU backend compiles with
# LLVM's optimisation off, and the tests run on one host device, whatever the environment says
# (tests/test_devices.py and tests/test_resume.py start processes of several devices,
# tests/test_distributed.py two processes of one). A memetic program compiles in about 40 % less
# XLA time so (factory20-open on an idle 2-core machine: 13 s against 21 s with two devices);
# the suite as a whole gains less, as tracing and the tests' NumPy work stay. Results are the
# same bit for bit at both optimisation levels and on any number of devices (factory20-open
# under `wait`, 10 seeds), and the subprocesses of the tests inherit these settings. (XLA's
# older loop emitter, --xla_cpu_use_fusion_emitters=false, compiles faster still but miscomputes
# Prins' split: tests/ga/test_decode.py fails with it.)
NO_LLVM_OPT = "--xla_backend_optimization_level=0"
HOST_DEVICES = "--xla_force_host_platform_device_count"  # jaxga._devices.FLAG (JAX not started)


def _flags_without_host_devices() -> list[str]:
    return [f for f in os.environ.get("XLA_FLAGS", "").split() if not f.startswith(HOST_DEVICES)]


os.environ["XLA_FLAGS"] = " ".join(
    [f for f in _flags_without_host_devices() if not f.startswith(NO_LLVM_OPT)] + [NO_LLVM_OPT])
os.environ["JAXGA_HOST_DEVICES"] = "1"

import jaxga  # noqa: E402  (after the flags)
from jaxga._devices import FLAG  # noqa: E402

assert FLAG == HOST_DEVICES


def devices_env(count: int) -> dict[str, str]:
    """This process's environment for a subprocess of ``count`` host devices:
    JAXGA_HOST_DEVICES=count and XLA_FLAGS without the host-device count (its other flags
    kept)."""
    return {**os.environ, "JAXGA_HOST_DEVICES": str(count),
            "XLA_FLAGS": " ".join(_flags_without_host_devices())}


def pytest_xdist_auto_num_workers(config):
    """``-n auto``: a worker more than the cores (``--maxprocesses`` still caps it). XLA
    compiles a program on one thread, most of the suite's time, so one worker per core
    leaves cores idle: on 2 cores the suite ran in 609 s with 3 workers, 886 s with 2, for
    the same total time of its tests."""
    return (os.cpu_count() or 1) + 1


@pytest.fixture(autouse=True, scope="session")
def _isolated_cache(tmp_path_factory):
    """Every test session gets its own cache directory (distances and compiled programs),
    shared by its worker processes and their subprocesses, so that a program two tests
    compile alike compiles once; the persistent compilation cache is on from the start, as
    the command line turns it on (JAX reads its folder at the first compilation only). It
    covers the tests under tests/, not the doctests of README.md and the modules. JAX writes
    an entry without a lock: a worker that reads one half-written warns and compiles again."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the session's folder, above each worker's own
    folder = root / "jaxga-cache"
    folder.mkdir(exist_ok=True)
    mp = pytest.MonkeyPatch()
    mp.setenv("JAXGA_CACHE_DIR", str(folder))
    jaxga.enable_compilation_cache()
    yield
    mp.undo()


@pytest.fixture(scope="session")
def open20():
    """factory20-open: the paper's points on an empty map."""
    return jaxga.load_scenario("factory20-open")


@pytest.fixture(scope="session")
def factory20():
    """factory20: the paper's points on the shipped factory map."""
    return jaxga.load_scenario("factory20")


TINY = {
    "name": "tiny",
    "grid": {"shape": [20, 20, 5], "resolution": 1.0,
             "obstacles": [{"min": [8.0, 0.0, 0.0], "max": [10.0, 15.0, 5.0], "kind": "building"}]},
    "depot": {"position": [1, 1, 0]},
    "fleet": {"size": 2, "speed": 1.0, "cruise_limit": 1000.0, "hover_limit": 1000.0},
    "costs": {"fixed": 100.0, "flight_per_m": 0.01, "hover_per_s": 0.001,
              "early_per_s": 0.5, "late_per_s": 10.0},
    "timing": {"policy": "wait"},
    "points": [
        {"id": 1, "position": [1, 11, 0], "window": [20, 30], "tolerance": [10, 40], "service": 5.0},
        {"id": 2, "position": [5, 11, 0], "window": [10, 50], "tolerance": [0, 60], "service": 5.0},
        {"id": 3, "position": [15, 3, 0], "window": [100, 120], "service": 10.0},
    ],
}


@pytest.fixture
def tiny_document():
    """A fresh copy of the tiny scenario's document, to modify in a test."""
    return copy.deepcopy(TINY)


@pytest.fixture
def tiny():
    """A tiny scenario: 3 points on a 20 x 20 x 5 grid with one wall."""
    return jaxga.scenario_io.scenario_from_document(copy.deepcopy(TINY), source="tiny")


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def random_problem(rng, n, *, slack=1.0, fleet=3, hard_share=0.2, battery=3000.0,
                   capacity_share=0.5):
    """A random instance without a grid: (distances (n+1, n+1) metres, float64 Params, ids).

    ``slack`` scales the tolerance margins; small values make most tours infeasible. Loads are
    whole numbers 0..9, and a UAV carries ``capacity_share`` of their sum.
    """
    from jaxga.distances import octile
    from jaxga.params import Params

    pos = rng.integers(0, 60, size=(n + 1, 3)) * np.array([1, 1, 0.2])
    distances = octile(pos[:, None] - pos[None]).astype(float)
    start = rng.uniform(0, 400, n)
    end = start + rng.uniform(10, 120, n)
    margin = rng.uniform(0, 60, (2, n)) * slack * (rng.uniform(size=n) > hard_share)
    f = lambda x: np.asarray(x, dtype=np.float64)  # noqa: E731
    params = Params(speed=f(0.8), fleet=f(fleet), fixed=f(100.0), flight_per_m=f(0.002),
                    hover_per_s=f(0.001), early_per_s=f(0.167), late_per_s=f(16.7),
                    cruise_limit=f(battery), hover_limit=f(battery * 4 / 3),
                    window_start=f(start), window_end=f(end),
                    tolerance_start=f(np.maximum(start - margin[0], 0)),
                    tolerance_end=f(end + margin[1]), service=f(rng.choice([20.0, 40.0, 60.0], n)),
                    capacity=f(0.0), load=f(rng.integers(0, 10, n)))
    params = params.replace(capacity=f(max(capacity_share * params.load.sum(), 1.0)))
    return distances, params, np.arange(n + 1)


def assert_chart(path, *, min_colours: int = 3) -> None:
    """``path`` is a PNG chart that a person can read: it decodes, is at least 400 x 300
    pixels, draws on a tenth of its area or more, and uses ``min_colours`` colours besides
    the background (data series, not a blank or one-colour image)."""
    import matplotlib.image

    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[0] >= 300 and image.shape[1] >= 400, image.shape
    rgb = np.round(image[..., :3] * 15).astype(int).reshape(-1, 3)
    colours, counts = np.unique(rgb, axis=0, return_counts=True)
    background = colours[np.argmax(counts)]
    drawn = (rgb != background).any(axis=1).mean()
    assert drawn >= 0.1, f"{path}: only {drawn:.1%} of the image is drawn"
    # colours covering at least 0.05 % of the image: lines and markers, not anti-aliasing
    visible = (counts >= 5e-4 * len(rgb)).sum() - 1
    assert visible >= min_colours, f"{path}: {visible} colours"


def assert_rows_priced_as_oracle(scenario, params, policy: str, seed: int, *,
                                 every_row: bool = True) -> None:
    """Random solutions in random rows of the engine's UAVs (all used, or with
    ``every_row`` False some rows left empty): the JAX cost of each row equals
    :func:`row_oracle`'s."""
    import jax
    import jax.numpy as jnp

    from jaxga.fleets import fleet_uavs
    from jaxga.ga.instance import make_instance
    from jaxga.search.timing import route_costs

    fm = jaxga.flight_map(scenario)
    inst = make_instance(fm.distances, params)
    uavs = len(fleet_uavs(scenario))
    costs = jax.jit(route_costs, static_argnums=2)
    rng = np.random.default_rng(seed)
    for _ in range(6):
        used = uavs if every_row else rng.integers(2, uavs + 1)
        routes = random_rows(rng, scenario.n, uavs, used)
        got = np.asarray(costs(jnp.asarray(routes), inst, policy))
        for row in range(uavs):
            part = routes[row][routes[row] > 0]
            want = row_oracle(scenario, params, fm, policy, row, part)
            assert got[row] == pytest.approx(want, rel=2e-6, abs=1e-4), (row, part)
        assert got[uavs] == 0.0  # the spare row is empty


def random_rows(rng, n: int, uavs: int, used: int):
    """A random solution of ``n`` points in ``used`` of ``uavs`` rows (and a spare row), shape
    (uavs + 1, n) int32: the points shuffled and cut into ``used`` routes, in random rows."""
    parts = np.split(rng.permutation(n) + 1,
                     np.sort(rng.choice(np.arange(1, n), used - 1, replace=False)))
    routes = np.zeros((uavs + 1, n), np.int32)
    for row, part in zip(rng.permutation(uavs), parts):
        routes[row, :len(part)] = part
    return routes


def row_oracle(scenario, params, fm, policy: str, row: int, nodes) -> float:
    """The oracle's penalised cost of one route (matrix indices ``nodes``) flown alone by the
    UAV of the engine's row ``row``, its station violations included."""
    from jaxga.evaluate import evaluate_indices, penalised_cost
    from jaxga.fleets import route_vehicles, row_vehicle, station_violations

    vehicle = route_vehicles(scenario, params, [row_vehicle(scenario, row)], 1)
    alone = evaluate_indices(fm.distances, params, [list(nodes)], policy=policy,
                             ids=scenario.node_ids, vehicles=vehicle)
    broken = tuple(v for v in alone.violations if v.kind != "unvisited")
    broken += tuple(station_violations(scenario, vehicle, alone.routes))
    return penalised_cost(dataclasses.replace(alone, violations=broken), fm.distances, params)


def stop_generation(best: np.ndarray, patience: int) -> int | None:
    """The generation at which a run of this best history (g + 1,) has gone ``patience``
    generations without a better best (None: never)."""
    last = 0
    for g in range(1, best.size):
        last = g if best[g] < best[g - 1] else last
        if g - last >= patience:
            return g
    return None
