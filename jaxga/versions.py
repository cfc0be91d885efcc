"""Versions of jaxga and its numeric stack, for bug reports."""

from __future__ import annotations

import platform
from importlib.metadata import PackageNotFoundError, version


def show_versions() -> str:
    """Print (and return) the versions of jaxga, Python, jax, jaxlib, numpy, scipy, chex and
    matplotlib, and the JAX devices."""
    lines = [f"python      {platform.python_version()} ({platform.machine()})"]
    for name in ("jaxga", "jax", "jaxlib", "numpy", "scipy", "chex", "matplotlib"):
        try:
            lines.append(f"{name:<11} {version(name)}")
        except PackageNotFoundError:
            lines.append(f"{name:<11} not installed")
    import jax

    lines.append(f"devices     {jax.devices()}")
    text = "\n".join(lines)
    print(text)
    return text
