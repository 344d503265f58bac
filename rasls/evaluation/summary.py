"""The evaluation's summaries: per-method statistics, the paper's Table I and Fig. 5."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rasls.evaluation.episodes import EpisodeRecord


def _stats(values: Sequence[float]) -> dict[str, float]:
    a = np.asarray(values, dtype=np.float64)
    if a.size == 0:
        return {"min": math.nan, "max": math.nan, "mean": math.nan, "std": math.nan}
    return {"min": float(a.min()), "max": float(a.max()), "mean": float(a.mean()),
            "std": float(a.std())}


def summarise(records: Sequence[EpisodeRecord], max_steps: int) -> dict[str, dict]:
    """The ``summary.json`` layout of DESIGN.md, per method."""
    summary: dict[str, dict] = {}
    for method in dict.fromkeys(r.method for r in records):
        mine = [r for r in records if r.method == method]
        padded = np.array([(r.coverage_per_step + [r.coverage_per_step[-1]] * max_steps)
                           [:max_steps + 1] for r in mine])
        summary[method] = {
            "episodes": len(mine),
            "success_rate": float(np.mean([r.success for r in mine])),
            "exploration_time_s": _stats([r.exploration_time_s for r in mine]),
            "path_length_m": _stats([r.path_length_m for r in mine]),
            "collisions_per_episode": float(np.mean([r.collisions for r in mine])),
            "ate_rmse_m_mean": float(np.mean([r.ate_rmse_m for r in mine])),
            "map_accuracy_mean": float(np.mean([r.map_accuracy for r in mine])),
            "coverage_per_step": padded.mean(axis=0).round(5).tolist(),
            "coverage_per_step_std": padded.std(axis=0).round(5).tolist(),
            "final_coverage_mean": float(np.mean([r.final_coverage for r in mine])),
            "planning_ms_per_decision": float(np.mean([r.planning_ms_per_decision for r in mine])),
        }
    return summary


def table_markdown(summary: dict[str, dict]) -> str:
    """The paper's Table I layout: exploration time and path length (min/max/avg/std), success."""
    lines = [
        "| Method | Time min (s) | Time max (s) | Time avg (s) | Time std (s) | Path min (m) "
        "| Path max (m) | Path avg (m) | Path std (m) | Success (%) |",
        "|---|" + "---:|" * 9,
    ]
    for method, s in summary.items():
        t, p = s["exploration_time_s"], s["path_length_m"]
        cells = [t["min"], t["max"], t["mean"], t["std"], p["min"], p["max"], p["mean"], p["std"]]
        lines.append(f"| {method} | " + " | ".join(f"{c:.2f}" for c in cells)
                     + f" | {100 * s['success_rate']:.1f} |")
    return "\n".join(lines) + "\n"


def plot_coverage(summary: dict[str, dict], out_png: Path) -> Path:
    from matplotlib.figure import Figure  # loaded only when drawing

    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for method, s in summary.items():
        mean = np.array(s["coverage_per_step"])
        std = np.array(s["coverage_per_step_std"])
        steps = np.arange(len(mean))
        ax.plot(steps, mean, label=method)
        ax.fill_between(steps, np.clip(mean - std, 0, 1), np.clip(mean + std, 0, 1), alpha=0.2)
    ax.set_xlabel("decision step")
    ax.set_ylabel("coverage")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    return out_png
