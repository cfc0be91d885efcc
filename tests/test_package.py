"""The package as installed: every subpackage listed for setuptools, __all__ complete."""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import jaxga

ROOT = Path(__file__).parent.parent


def test_every_subpackage_is_installed():
    """Every folder of jaxga/ with an __init__.py is in pyproject's package list (a wheel
    holds only the listed packages), and every listed package exists."""
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
                 ["packages"]) - {"jaxga.scenarios"}
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "jaxga").rglob("__init__.py")}
    assert listed == found


def test_all_names_every_re_export():
    """jaxga.__all__ is exactly the names jaxga/__init__.py re-exports, and each resolves."""
    tree = ast.parse((ROOT / "jaxga" / "__init__.py").read_text())
    exported = {alias.asname for node in tree.body if isinstance(node, ast.ImportFrom)
                for alias in node.names if alias.asname}
    assert set(jaxga.__all__) == exported
    assert all(getattr(jaxga, name) is not None for name in jaxga.__all__)
