"""A run's summary and its learning-curve figure."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

SUMMARY_WINDOW = 5
"""Logged batches the summary's ``recent_*`` figures average over."""


def summarise_run(result: Any) -> dict[str, Any]:
    """Counters, recent training figures (``recent_<key>``: the mean over the last
    :data:`SUMMARY_WINDOW` logged batches, ``recent_window_batches``) and the last greedy
    evaluation of a :class:`rasls.training.loop.TrainResult`."""
    history = result.history
    summary: dict[str, Any] = {"run_dir": str(result.run_dir), **vars(result.counters),
                               "recent_window_batches": SUMMARY_WINDOW}
    for key in ("episode_coverage", "episode_success", "episode_length", "reward", "loss_qvalue",
                "loss_actor", "alpha", "entropy", "frames_per_s"):
        values = [row[key] for row in history if key in row][-SUMMARY_WINDOW:]
        if values:
            summary[f"recent_{key}"] = float(np.mean(values))
    if result.evaluations:
        summary["last_evaluation"] = result.evaluations[-1]
    return summary


def plot_learning_curve(history: Sequence[dict[str, float]],
                        evaluations: Sequence[dict[str, float]], out_png: Path,
                        title: str = "") -> Path:
    """Coverage at episode end (training episodes and greedy evaluations), the Q loss and the
    temperature against collected frames."""
    fig = Figure(figsize=(13, 3.6))
    axes = fig.subplots(1, 3)
    rows = [r for r in history if "episode_coverage" in r]
    if rows:
        axes[0].plot([r["frames"] for r in rows], [r["episode_coverage"] for r in rows], ".-",
                     label="training episodes", alpha=0.7)
    if evaluations:
        axes[0].plot([e["frames"] for e in evaluations],
                     [e["eval_coverage"] for e in evaluations], "o-", label="greedy evaluation")
    axes[0].set(xlabel="frames (decision steps)", ylabel="explored-area rate", ylim=(0, 1.02))
    axes[0].legend(loc="lower right")
    for ax, key, label in ((axes[1], "loss_qvalue", "Q loss"), (axes[2], "alpha", "temperature")):
        rows = [r for r in history if key in r]
        ax.plot([r["frames"] for r in rows], [r[key] for r in rows])
        ax.set(xlabel="frames (decision steps)", ylabel=label)
        if key == "loss_qvalue" and rows and min(r[key] for r in rows) > 0:
            ax.set_yscale("log")
    fig.suptitle(title)
    fig.tight_layout()
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=110)
    return out_png
