"""Property-based tests (hypothesis) of the input boundary: the scenario loader and the command line.

Whatever a scenario document or an argument list holds, the result is either a usable scenario
(or a run) or one :class:`~jaxga.errors.JaxgaError` line that names the offending field or
option; no other exception escapes, and the command line never prints a traceback.
"""

from __future__ import annotations

import contextlib
import copy
import importlib.resources
import io
import json
import math
import os
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from jaxga.distances import compute_flight_map
from jaxga.cli import main
from jaxga.errors import JaxgaError, ScenarioError
from jaxga.grid import Box, Cylinder, Grid, occupancy, reachable
from jaxga.overrides import OVERRIDE_NAMES
from jaxga.params import params_from_scenario
from jaxga.scenario_io import load_scenario, scenario_from_document
from jaxga.solve import solve
from tests.conftest import TINY


def examples(n: int) -> settings:
    """Hypothesis settings for a property checked on ``n`` generated examples, without deadlines
    (the first calls import and warm up JAX)."""
    return settings(max_examples=n, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# --- TOML text of a document -------------------------------------------------------------------

def toml_text(document: dict) -> str:
    """``document`` as TOML: one ``key = inline value`` line per top-level key (no None)."""
    return "".join(f"{_toml_string(k)} = {_toml_value(v)}\n" for k, v in document.items())


def _toml_value(value) -> str:
    """A value as a TOML inline value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_toml_string(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
    return repr(value)  # an int or a float: Python's repr is TOML's syntax, inf and nan included


def _toml_string(text: str) -> str:
    """A TOML basic string: quotes, backslashes and control characters escaped."""
    escaped = "".join(
        "\\" + c if c in '"\\' else f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F else c
        for c in text
    )
    return f'"{escaped}"'


# --- valid documents ---------------------------------------------------------------------------

@st.composite
def _obstacle(draw, extent):
    """A box or a cylinder in half-metre steps, overlapping the grid of ``extent`` metres."""
    kind = draw(st.none() | st.sampled_from(["building", "no_fly"]))
    halves = [int(2 * e) for e in extent]
    if draw(st.booleans()):
        lo = [draw(st.integers(0, h - 1)) / 2 for h in halves]
        hi = [a + draw(st.integers(1, h)) / 2 for a, h in zip(lo, halves)]
        ob = {"min": lo, "max": hi}
    else:
        z0 = draw(st.integers(0, halves[2] - 1)) / 2
        ob = {"center": [draw(st.integers(0, h)) / 2 for h in halves[:2]],
              "radius": draw(st.integers(1, 4)) / 2,
              "z": [z0, z0 + draw(st.integers(1, halves[2])) / 2]}
    return ob if kind is None else {**ob, "kind": kind}


def _parsed(ob: dict):
    """The grid's obstacle for an obstacle table (kind left out: it blocks the same)."""
    if "center" in ob:
        return Cylinder(tuple(ob["center"]), ob["radius"], tuple(ob["z"]))
    return Box(tuple(ob["min"]), tuple(ob["max"]))


@st.composite
def _point(draw, pid, position):
    """A point table with a window, a service time and, perhaps, a tolerance window around it."""
    s = draw(st.floats(0, 1000))
    e = s + draw(st.floats(0, 200))
    point = {"id": pid, "position": position, "window": [s, e], "service": draw(st.floats(0, 100))}
    if draw(st.booleans()):
        point["tolerance"] = [draw(st.floats(0, s)), e + draw(st.floats(0, 200))]
    return point


@st.composite
def documents(draw):
    """Valid scenario documents: at most 6 x 6 x 3 cells, up to three obstacles, the depot and one
    to four points in free cells that the depot reaches."""
    shape = [draw(st.integers(1, 6)), draw(st.integers(1, 6)), draw(st.integers(1, 3))]
    resolution = draw(st.sampled_from([0.5, 1.0, 2.0]))
    extent = [n * resolution for n in shape]
    obstacles = draw(st.lists(_obstacle(extent), max_size=3))
    blocked = occupancy(Grid(tuple(shape), resolution, tuple(_parsed(o) for o in obstacles)))
    if blocked.all():
        obstacles, blocked = [], np.zeros(shape, dtype=bool)
    depot = draw(st.sampled_from([tuple(c) for c in np.argwhere(~blocked)]))
    region = [tuple(c) for c in np.argwhere(reachable(blocked, depot))]
    where = lambda cell: [(int(c) + draw(st.sampled_from([0.0, 0.5]))) * resolution for c in cell]  # noqa: E731
    n = draw(st.integers(1, 4))
    ids = draw(st.lists(st.integers(1, 10**6), min_size=n, max_size=n, unique=True))
    doc = {
        "grid": {"shape": shape, "resolution": resolution, "obstacles": obstacles},
        "depot": {"position": where(depot)},
        "fleet": {"size": draw(st.integers(1, 5)), "speed": draw(st.floats(0.1, 5)),
                  "cruise_limit": draw(st.floats(1, 1e4)), "hover_limit": draw(st.floats(1, 1e4))},
        "costs": {k: draw(st.floats(0, 100)) for k in
                  ("fixed", "flight_per_m", "hover_per_s", "early_per_s", "late_per_s")},
        "points": [draw(_point(pid, where(draw(st.sampled_from(region))))) for pid in ids],
    }
    options = {"name": st.text(min_size=1, max_size=8),
               "timing": st.fixed_dictionaries({"policy": st.sampled_from(["wait", "no_wait", "flexible"])}),
               "connectivity": st.sampled_from([26, 6])}
    for key in draw(st.lists(st.sampled_from(sorted(options)), unique=True)):
        (doc["grid"] if key == "connectivity" else doc)[key] = draw(options[key])
    return doc


def _assert_usable(scenario) -> None:
    """The scenario's parameters are finite and it survives a round trip through its document."""
    params = params_from_scenario(scenario)
    for name, value in params.arrays().items():
        assert np.all(np.isfinite(value)), name
    again = scenario_from_document(scenario.to_document(), source=scenario.source)
    assert again.fingerprint() == scenario.fingerprint()


@examples(100)
@given(doc=documents())
def test_valid_documents_load(doc, tmp_path_factory):
    """Every valid document loads, as a dictionary and as TOML text, to the same usable scenario
    whose shortest-path distances are finite and symmetric."""
    path = tmp_path_factory.getbasetemp() / "valid.toml"
    path.write_text(toml_text(doc), encoding="utf-8")
    s = scenario_from_document(doc, source=str(path))
    assert s.ids.tolist() == [p["id"] for p in doc["points"]]
    assert s.tolerances.tolist() == [p.get("tolerance", p["window"]) for p in doc["points"]]
    _assert_usable(s)
    assert load_scenario(path).fingerprint() == s.fingerprint()
    d = compute_flight_map(s.grid, s.node_positions).distances
    assert np.all(np.isfinite(d)) and np.array_equal(d, d.T) and np.all(np.diag(d) == 0)


# --- mutated documents -------------------------------------------------------------------------

EDGE_NUMBERS = [0, -0.0, -1, 0.5, 1e-300, 5e-324, 1e300, 2**31, 2**63, 10**400, -10**400,
                math.nan, math.inf, -math.inf]
_SCALARS = st.one_of(st.booleans(), st.integers(), st.floats(), st.sampled_from(EDGE_NUMBERS),
                     st.text(max_size=6))


def _values(scalars):
    """Any value built from ``scalars``: nested lists and tables of up to eight leaves."""
    return st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                        | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=8)


TOML_VALUES = _values(_SCALARS)
VALUES = _values(st.none() | _SCALARS)


def _paths(node, path=()):
    """Every path into a document, the root's ``()`` first."""
    yield path
    if isinstance(node, dict):
        children = node.items()
    elif isinstance(node, list):
        children = enumerate(node)
    else:
        children = ()
    for key, child in children:
        yield from _paths(child, path + (key,))


def _at(doc, path):
    """The value at ``path`` in ``doc``."""
    for key in path:
        doc = doc[key]
    return doc


def _mutate(data, doc, values):
    """One random structural change anywhere below the top of ``doc``: replace a value (by
    anything, or by an edge-case number), delete a key or an element, add an unknown key (the top
    level included), repeat an element. Returns the path to blame."""
    paths = list(_paths(doc))
    targets = {
        "replace": paths[1:],
        "edge": [p for p in paths if isinstance(_at(doc, p), (int, float))],
        "delete": paths[1:],
        "add_key": [p for p in paths if isinstance(_at(doc, p), dict)],
        "repeat": [p for p in paths if isinstance(_at(doc, p), list) and _at(doc, p)],
    }
    action = data.draw(st.sampled_from([a for a, t in targets.items() if t]), label="action")
    # uniform over the paths: sampled_from favours the first ones, the grid's, which the loader
    # checks first and so would hide every later change
    path = data.draw(st.randoms(use_true_random=True)).choice(targets[action])
    node = _at(doc, path)
    if action in ("replace", "edge"):
        _at(doc, path[:-1])[path[-1]] = data.draw(
            values if action == "replace" else st.sampled_from(EDGE_NUMBERS))
    elif action == "delete":
        parent = _at(doc, path[:-1])
        del parent[path[-1]]
        return path if isinstance(parent, dict) else path[:-1]
    elif action == "add_key":
        key = data.draw(st.from_regex(r"[a-z_]{1,8}", fullmatch=True).filter(lambda k: k not in node))
        node[key] = data.draw(values)
        return path + (key,)
    else:
        node.append(copy.deepcopy(data.draw(st.sampled_from(node))))
    return path


def _some_point(data, doc):
    """The index of one of the document's points."""
    return data.draw(st.integers(0, len(doc["points"]) - 1), label="point")


def _reverse_window(data, doc):
    """A window whose start is after its end."""
    k = _some_point(data, doc)
    s, e = doc["points"][k]["window"]
    doc["points"][k]["window"] = [e + data.draw(st.floats(0.5, 100)), s]
    return ("points", k, "window")


def _narrow_tolerance(data, doc):
    """A tolerance window that starts after the window's start or ends before its end."""
    k = _some_point(data, doc)
    (s, e), d = doc["points"][k]["window"], data.draw(st.floats(0.5, 50))
    S, E = doc["points"][k].get("tolerance", [s, e])
    doc["points"][k]["tolerance"] = data.draw(st.sampled_from([[s + d, E], [S, e - d]]))
    return ("points", k, "tolerance")


def _widen_tolerance(data, doc):
    """A tolerance window widened on both sides, perhaps below zero."""
    k = _some_point(data, doc)
    s, e = doc["points"][k]["window"]
    doc["points"][k]["tolerance"] = [s - data.draw(st.floats(0, 2000)), e + data.draw(st.floats(0, 1e6))]
    return ("points", k, "tolerance")


def _node(data, doc):
    """The depot or a point, as the path to its table."""
    return data.draw(st.sampled_from([("depot",)] + [("points", k) for k in range(len(doc["points"]))]))


def _move_outside(data, doc):
    """The depot or a point moved out of the grid along one axis."""
    node, axis = _node(data, doc), data.draw(st.integers(0, 2))
    extent = doc["grid"]["shape"][axis] * doc["grid"]["resolution"]
    value = data.draw(st.floats(-1e6, -1e-6) | st.floats(extent, extent + 1e6))
    _at(doc, node)["position"][axis] = value
    return node + ("position", axis)


def _cover(data, doc):
    """A new box obstacle around the depot or a point."""
    node = _node(data, doc)
    position = _at(doc, node)["position"]
    obstacles = doc["grid"].setdefault("obstacles", [])
    obstacles.append({"min": [p - 0.25 for p in position], "max": [p + 0.25 for p in position]})
    return ("grid", "obstacles", len(obstacles) - 1)


def _copy_id(data, doc):
    """One point takes another's id."""
    i, j = _some_point(data, doc), _some_point(data, doc)
    doc["points"][j]["id"] = doc["points"][i]["id"]
    return ("points", j, "id")


def _repeat_point(data, doc):
    """A point listed twice."""
    doc["points"].append(copy.deepcopy(doc["points"][_some_point(data, doc)]))
    return ("points", len(doc["points"]) - 1)


def _no_points(data, doc):
    """An empty list of points."""
    doc["points"] = []
    return ("points",)


def _inverted_obstacle(data, doc):
    """A new box with min >= max on an axis, or a cylinder whose bottom is not below its top."""
    lo, d = [data.draw(st.floats(0, 10)) for _ in range(3)], data.draw(st.floats(0, 5))
    if data.draw(st.booleans()):
        axis = data.draw(st.integers(0, 2))
        ob = {"min": lo, "max": [a + 1 if k != axis else a - d for k, a in enumerate(lo)]}
    else:
        ob = {"center": lo[:2], "radius": 1.0, "z": [lo[2], lo[2] - d]}
    doc["grid"].setdefault("obstacles", []).append(ob)
    return ("grid", "obstacles", len(doc["grid"]["obstacles"]) - 1)


SEMANTIC = [_reverse_window, _narrow_tolerance, _widen_tolerance, _move_outside, _cover, _copy_id,
            _repeat_point, _no_points, _inverted_obstacle]

_POINT_LABEL = re.compile(r"(points\[\d+\]) \(id [^)]*\)")
_PLACEMENT = re.compile(r": (depot|point \d+): ")


def _render(path) -> str:
    """A path as the loader's messages write it: ``grid.obstacles[0].min[1]``; a key that is not
    a bare TOML key is quoted."""
    text = ""
    for part in path:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            shown = part if re.fullmatch(r"[A-Za-z0-9_-]+", part) else repr(part)
            text += f".{shown}" if text else shown
    return text


def _names_a_blamed_field(message: str, blamed) -> bool:
    """Whether ``message`` names one of the ``blamed`` paths: the path itself, or an ancestor
    down to its entry (a point, an obstacle, a key of a top-level table); a change to the grid or
    to a position may instead be reported as the depot or a point lying outside the grid, in an
    obstacle or out of reach."""
    text = _POINT_LABEL.sub(r"\1", message)
    for path in blamed:
        if (not path or path[0] in ("grid", "depot") or "position" in path) and _PLACEMENT.search(text):
            return True
        entry = 3 if path[:2] == ("grid", "obstacles") else 2
        if any(_render(path[:n]) in text for n in range(min(entry, len(path)), len(path) + 1)):
            return True
    return False


@st.composite
def mutated(draw, values):
    """A valid document changed by a semantic mutation and/or up to two structural ones, as
    (the document, the paths to blame)."""
    data = draw(st.data())
    doc = draw(documents())
    blamed = []
    semantic = draw(st.none() | st.sampled_from(SEMANTIC))
    if semantic is not None:
        blamed.append(semantic(data, doc))
    for _ in range(draw(st.integers(0 if blamed else 1, 2))):
        blamed.append(_mutate(data, doc, values))
    return doc, blamed


def _check_outcome(load, source: str, blamed):
    """Load; a failure must be one JaxgaError line that names the source and a blamed field.
    Returns the scenario's fingerprint or the message."""
    try:
        scenario = load()
    except JaxgaError as exc:
        message = str(exc)
        assert "\n" not in message and message.startswith(f"{source}: "), message
        assert _names_a_blamed_field(message, blamed), (message, blamed)
        return message
    _assert_usable(scenario)
    return scenario.fingerprint()


@pytest.mark.filterwarnings("error::RuntimeWarning")
@examples(500)
@given(case=mutated(VALUES))
def test_mutated_documents_load_or_name_the_field(case):
    """A valid document with keys dropped or added, values of the wrong type or out of range,
    windows out of order, points outside the grid or in obstacles, duplicate ids and the like
    either loads to a usable scenario or raises one JaxgaError line naming a changed field."""
    doc, blamed = case
    _check_outcome(lambda: scenario_from_document(doc, source="case.toml"), "case.toml", blamed)


@examples(40)
@given(doc=VALUES.filter(lambda v: not isinstance(v, dict)))
def test_a_document_must_be_a_table(doc):
    """A document that is not a table (a list, a number, a string, None) raises one ScenarioError
    line."""
    with pytest.raises(ScenarioError, match=r"^doc: expected a table \(got .*\)$"):
        scenario_from_document(doc, source="doc")


@examples(150)
@given(case=mutated(TOML_VALUES))
def test_toml_file_behaves_as_its_document(case, tmp_path_factory):
    """A mutated document written as a TOML file loads to the same scenario, or fails with the
    same message, as the document itself."""
    doc, blamed = case
    path = tmp_path_factory.getbasetemp() / "mutated.toml"
    path.write_text(toml_text(doc), encoding="utf-8")
    from_dict = _check_outcome(lambda: scenario_from_document(doc, source=str(path)), str(path), blamed)
    assert _check_outcome(lambda: load_scenario(path), str(path), blamed) == from_dict


@examples(120)
@given(doc=documents(), data=st.data())
def test_damaged_files_load_or_fail_cleanly(doc, data, tmp_path_factory):
    """A TOML file with bytes cut, inserted or overwritten (invalid UTF-8 and TOML syntax errors
    included) either loads or raises one ScenarioError line that names the file."""
    raw = bytearray(toml_text(doc).encode())
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, len(raw)))
        cut = data.draw(st.integers(0, 3))
        raw[at:at + cut] = data.draw(st.binary(max_size=3) | st.sampled_from([b"[", b"=", b'"', b"\xff"]))
    path = tmp_path_factory.getbasetemp() / "damaged.toml"
    path.write_bytes(bytes(raw))
    _check_outcome(lambda: load_scenario(path), str(path), [()])


def test_deeply_nested_values_fail_cleanly(tmp_path):
    """A value nested far deeper than Python's recursion limit, in a document or in a TOML file,
    gives one ScenarioError line."""
    deep: list = []
    for _ in range(100_000):
        deep = [deep]
    doc = copy.deepcopy(TINY)
    doc["fleet"]["speed"] = deep
    _check_outcome(lambda: scenario_from_document(doc, source="deep"), "deep", [("fleet", "speed")])
    path = tmp_path / "deep.toml"
    path.write_text(toml_text(TINY).replace("[1, 1, 0]", "[" * 5000 + "]" * 5000))
    _check_outcome(lambda: load_scenario(path), str(path), [()])


@examples(50)
@example(doc=TINY, axis=0, far=False, depth=3.0)
@given(doc=documents(), axis=st.integers(0, 2), far=st.booleans(), depth=st.floats(0, 10))
def test_obstacles_outside_the_grid_block_nothing(doc, axis, far, depth):
    """A box or a cylinder that lies wholly outside the grid (beyond one face) blocks no cell."""
    s = scenario_from_document(doc)
    extent = s.grid.extent[axis]
    lo = [-1.0, -1.0, -1.0]
    hi = [e + 1 for e in s.grid.extent]
    lo[axis], hi[axis] = (extent + depth, extent + depth + 1) if far else (-depth - 1, -depth)
    outside = [Box(tuple(lo), tuple(hi))]
    if axis == 2:
        outside.append(Cylinder((1.0, 1.0), 5.0, (lo[2], hi[2])))
    grid = Grid(s.grid.shape, s.grid.resolution, s.grid.obstacles + tuple(outside))
    assert np.array_equal(occupancy(grid), occupancy(s.grid))


# --- the command line --------------------------------------------------------------------------

def run_cli(argv):
    """Run the command in-process; returns (exit code, stdout, stderr), argparse's exits included."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(argv))
        except SystemExit as exc:  # argparse's own checks exit from inside parse_args
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def assert_error(code, out, err, names):
    """Exit code 2, nothing on stdout, no traceback, and stderr ends with one ``error:`` line
    naming one of ``names``; lines before it may only be ``warning:`` lines (that the error
    should come alone is checked by test_errors_come_alone)."""
    assert "Traceback" not in err, err
    assert code == 2, (code, err)
    assert out == "", out
    *before, last = err.split("\n")[:-1] or [""]
    assert err.endswith("\n") and last.startswith("error: "), err
    assert all(line.startswith("warning: ") for line in before), err
    assert any(name in last for name in names), (err, names)


# TINY with eight points: the best of a random population differs from seed to seed
EIGHT = {**TINY, "points": TINY["points"] + [
    {"id": 3 + k, "position": xyz, "window": [0, 500], "tolerance": [0, 600], "service": 5.0}
    for k, xyz in enumerate([[3, 17, 0], [12, 18, 0], [17, 12, 0], [6, 4, 0], [18, 1, 0]], start=1)]}
# what the GA runs below use (one compiled program for them all): a random initial population only
RUN = ["--population", "32", "--generations", "0", "--seeds", "2", "--variant", "sga", "--quiet",
       "--json"]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The tiny scenario as a file, and files that are no scenario: binary, empty, not TOML, a
    folder."""
    root = tmp_path_factory.mktemp("cli")
    (root / "tiny.toml").write_text(toml_text(TINY), encoding="utf-8")
    (root / "eight.toml").write_text(toml_text(EIGHT), encoding="utf-8")
    (root / "binary.toml").write_bytes(bytes(range(256)))
    (root / "empty.toml").write_text("")
    (root / "broken.toml").write_text("[grid\nshape = ")
    (root / "folder.toml").mkdir()
    return root


GA_COMMANDS = ("solve", "sweep", "compare")
SMALL = ["--variant", "hybrid", "--population", "4", "--generations", "1", "--seeds", "1",
         "--quiet", "--json"]


def _base(command: str, scenario: str) -> list[str]:
    """An argument list that would run (briefly) if nothing were added to it."""
    if command == "evaluate":
        return ["evaluate", scenario, "--routes", "0-1-2-3-0", "--json"]
    return [command, scenario, *(["--param", "speed=1.0"] if command == "sweep" else []), *SMALL]


def _parses(kind, text: str) -> bool:
    """Whether ``kind(text)`` (int or float, as argparse and the CLI apply them) accepts ``text``."""
    try:
        kind(text)
    except ValueError:
        return False
    return True


def _option(option: str, values, names=()):
    """(argument tokens, names the error may use) for ``option`` given one of ``values``, written
    as two tokens or as ``option=value``."""
    names = (option, *names)
    return st.tuples(st.booleans(), values).map(
        lambda t: ([f"{option}={t[1]}"] if t[0] else [option, str(t[1])], names))


_NOT_INT = st.text(max_size=4).filter(lambda s: not _parses(int, s))
_NOT_FLOAT = st.text(max_size=4).filter(lambda s: not _parses(float, s))
_POSITIVE = {"speed", "cruise_limit", "hover_limit"}  # the others may be 0 (fleet: from 1)
_UNKNOWN_NAME = st.text(min_size=1, max_size=8).filter(
    lambda s: s.strip() not in OVERRIDE_NAMES and "=" not in s)


def _bad_number(name: str):
    """Values that ``name`` refuses: not finite, below its range, a fraction of a UAV."""
    if name == "fleet":
        low = st.floats(max_value=0.999) | st.floats(1, 100).filter(lambda x: x != int(x))
    elif name in _POSITIVE:
        low = st.floats(max_value=0.0)
    else:
        low = st.floats(max_value=-1e-9)
    return st.sampled_from([math.nan, math.inf, -math.inf]) | low


def _set_option(option: str, exclude=()):
    """``--set NAME=VALUE`` or ``--param NAME=V1,V2`` with an unknown name or a bad value (known
    names but those in ``exclude``)."""
    known = st.sampled_from([n for n in OVERRIDE_NAMES if n not in exclude])
    if option == "--set":
        bad_value = lambda n: _NOT_FLOAT | _bad_number(n).map(repr)  # noqa: E731
    else:
        bad_value = lambda n: (  # noqa: E731
            st.sampled_from(["", ",", " , "])
            | st.lists(st.floats(0.1, 10).map(repr) | _NOT_FLOAT.filter(lambda s: "," not in s and s.strip()),
                       min_size=1, max_size=3).filter(lambda v: any(not _parses(float, x) for x in v)).map(",".join)
            | st.tuples(st.floats(0.1, 10), _bad_number(n)).map(lambda t: f"{t[0]!r},{t[1]!r}"))
    unknown = st.tuples(_UNKNOWN_NAME, st.just("1")).map(lambda t: (t[0], t[1], repr(t[0].strip())))
    bad = known.flatmap(lambda n: st.tuples(st.just(n), bad_value(n), st.just(repr(n))))
    return st.tuples(st.booleans(), unknown | bad).map(
        lambda t: ([f"{option}={t[1][0]}={t[1][1]}"] if t[0] else [option, f"{t[1][0]}={t[1][1]}"],
                   (option, t[1][2])))


def _bad_options(command: str):
    """One option that ``command`` must refuse."""
    if command == "evaluate":
        return _set_option("--set") | _option("--policy", st.text(max_size=6).filter(
            lambda s: s not in ("wait", "no_wait", "flexible")))
    options = [
        _option("--population", st.integers(max_value=1), ["population"]),
        _option("--generations", st.integers(max_value=-1), ["generations"]),
        _option("--seeds", st.integers(max_value=0), ["seeds"]),
        _option("--patience", st.integers(max_value=0), ["patience"]),
        _option("--time-limit", st.floats(max_value=0.0) | st.just(math.nan), ["time_limit"]),
        _option("--population", _NOT_INT),
        _option("--generations", _NOT_INT),
        _option("--seeds", _NOT_INT),
        _option("--patience", _NOT_INT),
        _option("--time-limit", _NOT_FLOAT),
        _option("--split", st.text(max_size=6).filter(lambda s: s not in ("optimal", "greedy"))),
        # sweep's own --param speed=... hides a bad --set speed=... (test_sweep_checks_every_set)
        _set_option("--set", exclude=("speed",) if command == "sweep" else ()),
    ]
    if command != "compare":
        options.append(_option("--variant", st.text(max_size=6).filter(
            lambda s: s not in ("hybrid", "aga", "sga"))))
    if command == "sweep":
        options += [_set_option("--param"),
                    _option("--mode", st.text(max_size=6).filter(lambda s: s not in ("one-at-a-time", "grid")))]
    return st.one_of(options)


@examples(200)
@given(data=st.data(), command=st.sampled_from(("evaluate",) + GA_COMMANDS))
def test_bad_options_are_one_line_errors(files, data, command):
    """Any argument list with one or two bad options (unknown parameter names, values that are not
    numbers or out of range, populations below 2, negative generations, no seeds, a time limit or
    patience that is not positive, unknown choices) exits with 2, without a traceback, with an
    error line naming an offending option or parameter."""
    bad = data.draw(st.lists(_bad_options(command), min_size=1, max_size=2))
    argv = _base(command, str(files / "tiny.toml")) + [token for tokens, _ in bad for token in tokens]
    assert_error(*run_cli(argv), [name for _, names in bad for name in names])


@pytest.mark.parametrize("command", ("evaluate",) + GA_COMMANDS)
def test_options_are_spelled_in_full(files, command):
    """No option is taken by an abbreviation (``--js`` was ``--json``), and a value that reads
    as an option is the missing value of the option before it, named as such (hypothesis
    found ``--population --s`` reported as an ambiguous ``--s``)."""
    argv = _base(command, str(files / "tiny.toml"))
    assert_error(*run_cli(argv + ["--js"]), ["unrecognized arguments: --js"])
    assert_error(*run_cli(argv + ["--set", "--p"]), ["argument --set: expected one argument"])


def _missing(name: str) -> bool:
    """Whether ``name`` is neither a file nor a shipped scenario, and reads as an argument rather
    than an option (argparse takes ``-x`` for an option)."""
    shipped = importlib.resources.files("jaxga.scenarios").joinpath(f"{name}.toml")
    return not name.startswith("-") and not os.path.exists(name) and not os.path.exists(str(shipped))


@examples(120)
@given(command=st.sampled_from(("info", "evaluate") + GA_COMMANDS), data=st.data())
def test_bad_scenarios_are_one_line_errors(files, command, data):
    """An unknown scenario name, a missing file, a name too long for the OS, a folder, or a file
    that is binary, empty or not TOML exits with 2, without a traceback, with an error line
    naming the scenario."""
    name = data.draw(st.one_of(
        st.text(min_size=1, max_size=12).filter(_missing),
        st.text(alphabet="ab/", min_size=250, max_size=600).filter(_missing),
        st.text(min_size=1, max_size=8).map(lambda s: str(files / "missing" / s)).filter(_missing),
        st.sampled_from(["binary.toml", "empty.toml", "broken.toml", "folder.toml"]).map(lambda s: str(files / s)),
    ))
    argv = ["info", name] if command == "info" else _base(command, name)
    assert_error(*run_cli(argv), [name, repr(name)])


@examples(120)
@given(routes=st.text(alphabet="0123459-; x", max_size=16))
def test_any_routes_text_is_evaluated_or_refused(files, routes):
    """evaluate with any --routes text prints a plan (exit 0, or 3 when infeasible) or exits with 2
    and one error line about the routes."""
    code, out, err = run_cli(["evaluate", str(files / "tiny.toml"), "--routes", routes, "--json"])
    assert "Traceback" not in err
    if code == 2:
        assert_error(code, out, err, ["routes"])
    else:
        plan = json.loads(out)
        assert set(plan) >= {"cost", "feasible", "routes"}
        assert code == (0 if plan["feasible"] else 3)


def test_zero_generations_is_a_run_of_the_initial_population(files):
    """--generations 0 is valid (Config allows it: generation 0 is the initial population): solve
    prints its document, and every run converged at generation 0."""
    code, out, err = run_cli(["solve", str(files / "eight.toml"), *RUN])
    doc = json.loads(out)
    assert code == (0 if doc["best"]["feasible"] else 3) and "Traceback" not in err
    assert set(doc) >= {"best", "runs", "timing"}
    assert [r["converged_at"] for r in doc["runs"]] == [0, 0]


def test_sweep_checks_every_set(files):
    """sweep refuses a bad --set value even for a parameter that --param also varies."""
    argv = ["sweep", str(files / "eight.toml"), "--param", "speed=1.0", "--set", "speed=nan", *RUN]
    assert_error(*run_cli(argv), ["speed"])


@pytest.mark.parametrize("argv", [
    ["solve", "--set", "speed=0.1", "--population", "1"],
    ["compare", "--set", "speed=0.1", "--seeds", "0"],
    ["sweep", "--param", "speed=0.1,0"],
], ids=["solve", "compare", "sweep"])
def test_errors_come_alone(files, argv):
    """An argument list that is refused gives the error line alone, without the warnings that a
    run with its valid settings would print first."""
    code, out, err = run_cli([argv[0], str(files / "tiny.toml"), *argv[1:], "--quiet"])
    assert_error(code, out, err, ["population", "seeds", "speed"])
    assert err.count("\n") == 1, err


def test_a_seed_beyond_32_bits_does_not_repeat_seed_0(files):
    """Seed 2**32 is refused by name (the PRNG folds in 32 bits, so it would silently repeat
    seed 0's run)."""
    with pytest.raises(JaxgaError, match=r"seeds: must lie in 0 \.\. 4294967295.*4294967296"):
        solve(str(files / "eight.toml"), seeds=[0, 2**32], population=32, generations=0,
              variant="sga")
