"""Where ``--out`` goes: checked before any run, the checkpoints it holds while running, and
the result files written into it (docs/cli.md lists them per command)."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from .. import plots
from ..compare import variant_checkpoint
from ..errors import ParameterError
from ..output import write_csv, write_json
from ..params import VARIANTS

CHECKPOINT = "checkpoint.npz"  # in --out while a command runs (docs/cli.md, --resume)


def _unmakeable(folder: Path) -> str | None:
    """Why ``folder`` cannot be made or written into, or None."""
    existing = next(p for p in (folder, *folder.parents) if p.exists())
    if not existing.is_dir():
        return f"{existing} is a file, not a folder"
    if not os.access(existing, os.W_OK | os.X_OK):
        return f"{existing} is not writable"
    return None


def check_folder(option: str, path: str | Path) -> Path:
    """``path`` as a folder results may be written into (made if missing, later).

    Raises:
        ParameterError: naming the option and the path, when it is a file or cannot be made.
    """
    path = Path(path)
    why = _unmakeable(path)
    if why is not None:
        raise ParameterError(f"{option} {path}: cannot be used as a folder: {why}")
    return path


def check_file(option: str, path: str | Path) -> Path:
    """``path`` as a file that may be written (its folder made if missing, later).

    Raises:
        ParameterError: naming the option and the path, when it is a folder or its folder
        cannot be made.
    """
    path = Path(path)
    if path.is_dir():
        raise ParameterError(f"{option} {path}: is a folder, not a file")
    why = _unmakeable(path.parent)
    if why is not None:
        raise ParameterError(f"{option} {path}: cannot be written: {why}")
    return path


def checkpoints(out: str | Path) -> list[Path]:
    """The checkpoint files a command left in ``out``: one, or one per variant (compare)."""
    folder = Path(out)
    names = [folder / CHECKPOINT] + [variant_checkpoint(folder / CHECKPOINT, v) for v in VARIANTS]
    return [path for path in names if path.is_file()]


def prepare(args) -> Path | None:
    """Check --out and --resume before any run; returns the checkpoint file (or None).

    Raises:
        ParameterError: --out cannot hold results, --resume lacks --out, or --out holds the
        checkpoint of an unfinished run and --resume was not given.
    """
    if args.resume and not args.out:
        raise ParameterError("--resume: needs --out DIR, the folder of the interrupted run")
    if not args.out:
        return None
    out = check_folder("--out", args.out)
    held = checkpoints(out)
    if held and not args.resume:
        raise ParameterError(
            f"--out {args.out}: it holds {held[0].name}, the checkpoint of an unfinished run; "
            "add --resume to go on from it, or delete it to start afresh")
    return out / CHECKPOINT


def finish(out: str | Path) -> None:
    """Remove the checkpoints in ``out`` once the results are written there."""
    for stale in checkpoints(out):
        stale.unlink()


def write(out: str | Path | None, writer: Callable[[Any, Path], list[Path]], results) -> list[Path]:
    """Write ``results`` into --out with ``writer`` (one of the ``write_*`` below), then remove
    the checkpoints; returns the files written (none without --out)."""
    if not out:
        return []
    written = writer(results, Path(out))
    finish(out)
    return written


def wrote(out: str | Path, paths: Iterable[Path]) -> str:
    """The line that names the files written into ``out``."""
    return f"wrote {out}/: " + ", ".join(Path(p).name for p in paths)


def write_solve(result, out: str | Path) -> list[Path]:
    """A solve's files: the best plan (with its request), the whole result, the runs, and the
    route map (unless the scenario has no positions to draw), convergence and schedule
    charts."""
    out, best = Path(out), result.plan()
    history = result.best_history.shape[-1]
    drawable = result.scenario.node_positions is not None
    return [
        write_json(out / "plan.json", {**best.to_dict(), "request": result.request}),
        write_json(out / "solve.json", result.to_json()),
        write_csv(out / "runs.csv", result.runs()),
        *([plots.route_map(best, result.scenario, out / "route-map.png")] if drawable else []),
        plots.convergence(result.best_history.reshape(-1, history),
                          result.mean_history.reshape(-1, history),
                          out / "convergence.png", stages=result.stages,
                          title=f"{result.scenario.name}, {result.variant}: "
                                f"{len(result.plans)} run(s), best {best.cost:.2f} yuan"),
        plots.schedule_chart(best, out / "schedule.png"),
    ]


def write_sweep(study, out: str | Path) -> list[Path]:
    """A sweep's files: the document, the runs, the summary, one chart per parameter."""
    out = Path(out)
    return [
        write_json(out / "sweep.json", study.to_json()),
        write_csv(out / "runs.csv", study.records()),
        write_csv(out / "summary.csv", study.summary_rows()),
        *[plots.sensitivity(study, name, out / f"sensitivity-{name}.png")
          for name in study.values],
    ]


def write_compare(comparison, out: str | Path) -> list[Path]:
    """A comparison's files: the document and the variants' convergence chart."""
    out = Path(out)
    return [write_json(out / "compare.json", comparison.to_json()),
            plots.variant_convergence(comparison, out / "convergence.png")]
