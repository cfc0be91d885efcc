"""The paper study: every table present, our numbers taken from the runs."""

from __future__ import annotations

from jaxga import paper


def test_reproduce_and_render(tmp_path):
    """A small study renders Tables 5-9 with the paper's figures beside ours and its charts."""
    study = paper.reproduce(scenarios=("factory20-open",), seeds=2, population=30,
                            generations=8, figures=tmp_path)
    text = paper.render(study)
    for table in range(5, 10):
        assert f"Table {table}" in text
    tables = study["scenarios"]["factory20-open"]
    fast = [s for s in tables["sweep"].settings() if s["params"] == {"speed": 3.0}][0]
    assert f"| 3 | {fast['summary']['best_cost']:.2f} (202.1) |" in text
    hybrid = tables["compare"].rows()[0]
    assert f"| hybrid | {hybrid['converged_at']} (20) | {hybrid['uavs']} (3) |" in text
    assert "750.1 m" in text and "Why our numbers differ" in text
    assert (tmp_path / "factory20-open-sensitivity-service.png").exists()
    assert study["programs"] <= 4
    doc = paper.study_json(study)
    assert len(doc["scenarios"]["factory20-open"]["tables6to9"]["settings"]) == 16
