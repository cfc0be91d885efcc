"""Scenario loading and validation."""

from __future__ import annotations

import importlib.resources

import pytest

import jaxga
from jaxga.errors import ScenarioError
from jaxga.scenario_io import load_scenario, scenario_from_document


def test_shipped_scenarios_load():
    """Both shipped scenarios load by name, with the paper's 20 points and Table 3's values."""
    assert {"factory20", "factory20-open"} <= set(jaxga.shipped_scenarios())
    for name in ("factory20", "factory20-open"):
        s = load_scenario(name)
        assert s.n == 20 and s.fleet.size == 5 and s.fleet.speed == 0.8
        assert s.service[0] == 60.0 and all(s.service[1:] == 40.0)
        assert s.ids.tolist() == list(range(1, 21))
        hard = [int(i) for i, w, t in zip(s.ids, s.windows, s.tolerances) if (w == t).all()]
        assert hard == [6, 16]
    assert load_scenario("factory20").grid.obstacles
    assert not load_scenario("factory20-open").grid.obstacles


def test_load_by_path(tmp_path):
    """A scenario can be named by its path."""
    src = importlib.resources.files("jaxga.scenarios") / "factory20-open.toml"
    path = tmp_path / "mine.toml"
    path.write_text(src.read_text())
    assert load_scenario(path).name == "factory20-open"


def test_tolerance_defaults_to_window(tiny):
    """A point without a tolerance window is hard."""
    assert tiny.tolerances[2].tolist() == tiny.windows[2].tolist() == [100, 120]


def _set(doc, path, value):
    node = doc
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


BAD = [
    # (what to change, value, words the message must hold)
    (("points", 0, "window"), [40, 30], ["points[0] (id 1).window", "40", "30"]),
    (("points", 0, "tolerance"), [25, 40], ["points[0] (id 1).tolerance", "25"]),
    (("points", 0, "tolerance"), [10, 28], ["points[0] (id 1).tolerance", "28"]),
    (("points", 1, "service"), -5.0, ["points[1] (id 2).service", "-5"]),
    (("points", 1, "window"), [-1, 50], ["points[1] (id 2).window[0]", "-1"]),
    (("points", 1, "service"), "forty", ["points[1] (id 2).service", "forty"]),
    (("points", 1, "id"), 1, ["points[1].id", "duplicate id 1"]),
    (("points", 1, "id"), 0, ["points[1].id", "0"]),
    (("points", 2, "position"), [25, 3, 0], ["point 3", "outside the grid", "25"]),
    (("points", 2, "position"), [9, 5, 0], ["point 3", "inside an obstacle"]),
    (("depot", "position"), [8.5, 2, 1], ["depot", "inside an obstacle"]),
    (("points", 0, "windw"), [1, 2], ["points[0].windw", "unknown key"]),
    (("fleet", "speeed"), 2.0, ["fleet.speeed", "unknown key"]),
    (("fleet", "speed"), 0.0, ["fleet.speed", "positive", "0.0"]),
    (("fleet", "size"), 2.5, ["fleet.size", "integer", "2.5"]),
    (("costs", "late_per_s"), True, ["costs.late_per_s", "number", "True"]),
    (("timing", "policy"), "early", ["timing.policy", "'early'"]),
    (("grid", "shape"), [20, 20], ["grid.shape", "3 numbers"]),
    (("grid", "connectivity"), 8, ["grid.connectivity", "8"]),
    (("grid", "obstacles", 0, "kind"), "tree", ["grid.obstacles[0].kind", "'tree'"]),
]


@pytest.mark.parametrize("path,value,words", BAD, ids=[".".join(map(str, b[0])) for b in BAD])
def test_bad_field_named(tiny_document, path, value, words):
    """Each bad field gives one ScenarioError line naming the field and the value."""
    _set(tiny_document, path, value)
    with pytest.raises(ScenarioError) as info:
        scenario_from_document(tiny_document, source="tiny.toml")
    message = str(info.value)
    assert "\n" not in message and message.startswith("tiny.toml: ")
    for word in words:
        assert word in message


def test_missing_key_named(tiny_document):
    """A missing required key is named."""
    del tiny_document["fleet"]["hover_limit"]
    with pytest.raises(ScenarioError, match=r"fleet\.hover_limit: missing required key"):
        scenario_from_document(tiny_document)


def test_unreachable_point_named(tiny_document):
    """A point walled in (but not inside an obstacle) is reported as unreachable by id."""
    tiny_document["grid"]["obstacles"] += [
        {"min": [14.0, 2.0, 0.0], "max": [17.0, 3.0, 5.0]},
        {"min": [14.0, 4.0, 0.0], "max": [17.0, 5.0, 5.0]},
        {"min": [14.0, 3.0, 0.0], "max": [15.0, 4.0, 5.0]},
        {"min": [16.0, 3.0, 0.0], "max": [17.0, 4.0, 5.0]},
    ]
    with pytest.raises(ScenarioError, match=r"point 3: .* cannot be reached from the depot"):
        scenario_from_document(tiny_document)


def test_missing_file_and_bad_toml(tmp_path):
    """A missing file and a file that is not TOML give ScenarioError."""
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [unclosed\n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(bad)


def test_cylinder_obstacle(tiny_document):
    """A cylinder that covers a point is rejected; the file round-trips through to_document."""
    tiny_document["grid"]["obstacles"].append({"center": [15.5, 3.5], "radius": 1.0, "z": [0, 3]})
    with pytest.raises(ScenarioError, match="point 3: .*inside an obstacle"):
        scenario_from_document(tiny_document)
    tiny_document["grid"]["obstacles"][-1]["center"] = [15.5, 8.5]
    s = scenario_from_document(tiny_document)
    again = scenario_from_document(s.to_document())
    assert again.fingerprint() == s.fingerprint()
