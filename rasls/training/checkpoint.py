"""Training checkpoints: written atomically, refused clearly when corrupt or mismatched.

A run folder holds ``checkpoints/<frames>/`` folders, each with ``state.pt`` (networks,
optimisers, temperature, counters, RNG states, the resolved config, the logs so far) and
``replay.pt`` (the filled part of the replay buffer), and a ``checkpoints/latest`` file naming
the newest complete one. A checkpoint is first written under a temporary name and renamed into
place, and ``latest`` is replaced atomically after it; the folder ``latest`` names is never
removed before ``latest`` names another (a checkpoint rewritten at the same frame count goes to
``<frames>-1`` and the old one is removed afterwards), so a run killed at any moment leaves a
complete checkpoint that ``latest`` names.
"""

from __future__ import annotations

import os
import random
import re
import shutil
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch

from rasls.training.replay import save_replay

FORMAT = "rasls-checkpoint/1"
"""The ``format`` entry of ``state.pt``."""
CHECKPOINTS = "checkpoints"
LATEST = "latest"
STATE = "state.pt"
REPLAY = "replay.pt"
FOLDER = re.compile(r"(\d+)(?:-(\d+))?")
"""A checkpoint folder's name: ``<frames>``, or ``<frames>-1`` rewritten at the same frames."""


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message names the path and what is wrong."""


@dataclass
class Counters:
    """Where a run stands; a resumed run continues from these."""

    frames: int = 0
    """Environment decision steps collected."""
    batches: int = 0
    updates: int = 0
    episodes: int = 0


def rng_state() -> dict[str, Any]:
    """The training process's random streams (the environments seed their own)."""
    return {"torch": torch.get_rng_state(), "python": random.getstate()}


def set_rng_state(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    random.setstate(state["python"])


def save_checkpoint(run_dir: Path, *, modules: dict[str, Any], counters: Counters,
                    config: dict[str, Any], replay_buffer: Any, keep: int,
                    logs: dict[str, Any] | None = None) -> Path:
    """Write a checkpoint of ``modules`` (objects with ``state_dict``), the replay buffer and
    the run's ``logs`` so far, point ``latest`` at it and delete all but the newest ``keep``;
    returns its folder."""
    root = Path(run_dir) / CHECKPOINTS
    root.mkdir(parents=True, exist_ok=True)
    final = root / f"{counters.frames:010d}"
    tmp = root / f".tmp-{counters.frames:010d}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    state = {"format": FORMAT, "counters": asdict(counters), "config": config,
             "rng": rng_state(), "logs": logs or {},
             "modules": {name: module.state_dict() for name, module in modules.items()}}
    torch.save(state, tmp / STATE)
    save_replay(replay_buffer, tmp / REPLAY)
    named = _named_by_latest(root)
    if final.name == named:  # a rewrite: keep the one latest names until latest moves
        final = root / f"{final.name}-1"
    if final.exists():  # named by nothing: what a killed write left
        shutil.rmtree(final)
    os.replace(tmp, final)
    pointer = root / f".{LATEST}.tmp"
    pointer.write_text(final.name + "\n")
    os.replace(pointer, root / LATEST)
    _prune(root, final, keep)
    return final


def _named_by_latest(root: Path) -> str | None:
    pointer = root / LATEST
    return pointer.read_text().strip() if pointer.is_file() else None


def _frames_of(folder: Path) -> int | None:
    match = FOLDER.fullmatch(folder.name)
    return int(match.group(1)) if match else None


def _prune(root: Path, newest: Path, keep: int) -> None:
    """Delete the checkpoints at or past ``newest``'s frame count (superseded: a rewrite, or
    the later checkpoints of a run resumed from an earlier one) and all but the newest
    ``keep`` of the others, ``newest`` included."""
    frames = _frames_of(newest)
    folders = sorted((f, p) for p in root.iterdir()
                     if p.is_dir() and p != newest and (f := _frames_of(p)) is not None)
    older = [p for f, p in folders if f < frames]
    for old in [p for f, p in folders if f >= frames] + older[:max(0, len(older) - keep + 1)]:
        shutil.rmtree(old)


def latest_checkpoint(run_dir: Path) -> Path:
    """The newest complete checkpoint folder of ``run_dir``."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise CheckpointError(f"resume={run_dir}: no such run folder")
    pointer = run_dir / CHECKPOINTS / LATEST
    if not pointer.is_file():
        raise CheckpointError(f"resume={run_dir}: the run has no checkpoint yet "
                              f"({pointer} is missing)")
    folder = run_dir / CHECKPOINTS / pointer.read_text().strip()
    if not (folder / STATE).is_file():
        raise CheckpointError(f"resume={run_dir}: {pointer} names {folder.name}, which has no "
                              f"{STATE}")
    return folder


def load_checkpoint(folder: Path) -> dict[str, Any]:
    """``state.pt`` of a checkpoint folder, checked for its format (loaded weights-only: the
    state is tensors and plain data)."""
    path = Path(folder) / STATE
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises many types for a damaged file
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(err).__name__}: "
                              f"{err})") from err
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        got = state.get("format") if isinstance(state, dict) else type(state).__name__
        raise CheckpointError(f"{path}: format {got!r}, expected {FORMAT!r}")
    for key in ("counters", "config", "rng", "modules"):
        if key not in state:
            raise CheckpointError(f"{path}: the checkpoint has no {key!r} entry")
    return state


def restore_modules(state: dict[str, Any], modules: dict[str, Any], where: Path) -> None:
    """Load every module's state, refusing a checkpoint whose networks do not match."""
    saved = state["modules"]
    missing = sorted(set(modules) - set(saved))
    if missing:
        raise CheckpointError(f"{where}: the checkpoint has no state for {missing}")
    for name, module in modules.items():
        try:
            module.load_state_dict(saved[name])
        except (RuntimeError, KeyError, ValueError) as err:
            raise CheckpointError(f"{where}: the saved {name!r} does not match this "
                                  f"configuration ({err})") from err
