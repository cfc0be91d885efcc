"""JAX set-up: one XLA host device per CPU core, and the persistent compilation cache.

XLA's CPU backend runs most fused loops of one device on one thread, so a single device leaves
the other cores idle. Before JAX is imported, and only if the user has not configured
``--xla_force_host_platform_device_count`` (or ``JAXGA_HOST_DEVICES``) already, jaxga asks
for one host device per core (at most 8); :func:`jaxga.solve` then lays its runs across them.
``JAXGA_HOST_DEVICES=1`` keeps a single device. Results do not depend on the device count.
"""

from __future__ import annotations

import os
import sys

FLAG = "--xla_force_host_platform_device_count"


def request_host_devices() -> None:
    """Add the host-device flag to ``XLA_FLAGS`` if JAX is not imported and nobody set it."""
    if "jax" in sys.modules or FLAG in os.environ.get("XLA_FLAGS", ""):
        return
    wanted = os.environ.get("JAXGA_HOST_DEVICES")
    count = int(wanted) if wanted and wanted.isdigit() else min(os.cpu_count() or 1, 8)
    if count > 1:
        os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} {FLAG}={count}".strip()


def enable_compilation_cache(path: str | None = None) -> str:
    """Keep compiled GA programs on disk (``$JAXGA_CACHE_DIR/xla`` by default), so a later
    process with the same configuration and shapes loads them instead of compiling again.
    Returns the folder used."""
    import jax

    from .distances import cache_dir

    folder = path or str(cache_dir() / "xla")
    jax.config.update("jax_compilation_cache_dir", folder)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    return folder
