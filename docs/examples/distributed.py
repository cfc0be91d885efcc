"""One jaxga.solve call over two JAX processes on this machine (jax.distributed).

Run: ``python docs/examples/distributed.py``. It starts two copies of itself as processes 0
and 1 of one JAX job (coordinator on a free localhost port), each with half of the cores as
XLA host devices. Both make the same ``jaxga.solve`` call; the batch's runs are laid over the
devices of both processes, every process gets the whole result, and process 0 prints it.
On several machines, start the worker on each with the first machine's address:
``python docs/examples/distributed.py --worker ID --processes N --coordinator HOST:PORT``.
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys


def worker(process_id: int, processes: int, coordinator: str) -> None:
    """Join the JAX job as ``process_id`` of ``processes`` and solve; process 0 prints."""
    import jaxga  # first: it sets up the host devices before JAX starts
    import jax

    jax.distributed.initialize(coordinator_address=coordinator, num_processes=processes,
                               process_id=process_id)
    result = jaxga.solve("factory20-open", seeds=8, variant="hybrid", population=60,
                         generations=40)
    if jax.process_index() == 0:
        print(f"{jax.process_count()} processes, {jax.device_count()} devices "
              f"({jax.local_device_count()} here)")
        print(result.summary())


def launch(processes: int) -> int:
    """Start ``processes`` workers on localhost and wait for them; the worst exit code."""
    with socket.socket() as s:
        s.bind(("localhost", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "JAXGA_HOST_DEVICES": str(max(1, (os.cpu_count() or 1) // processes))}
    workers = [subprocess.Popen([sys.executable, __file__, "--worker", str(i), "--processes",
                                 str(processes), "--coordinator", f"localhost:{port}"], env=env)
               for i in range(processes)]
    return max(w.wait() for w in workers)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", type=int, help="run as this process id (default: launch)")
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--coordinator", help="HOST:PORT of process 0")
    args = parser.parse_args()
    if args.worker is None:
        sys.exit(launch(args.processes))
    worker(args.worker, args.processes, args.coordinator)
