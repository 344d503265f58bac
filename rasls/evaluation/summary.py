"""The evaluation's summaries: per-method statistics with 95 % confidence intervals over the
policies (training seeds) and episodes (:mod:`rasls.evaluation.intervals`), the paper's Table I
and Fig. 5."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rasls.evaluation.episodes import EpisodeRecord
from rasls.evaluation.intervals import mean_interval, success_interval


def _stats(values: Sequence[float]) -> dict[str, float]:
    a = np.asarray(values, dtype=np.float64)
    if a.size == 0:
        return {"min": math.nan, "max": math.nan, "mean": math.nan, "std": math.nan}
    return {"min": float(a.min()), "max": float(a.max()), "mean": float(a.mean()),
            "std": float(a.std())}


def by_policy(records: Sequence[EpisodeRecord]) -> dict[str, list[EpisodeRecord]]:
    groups: dict[str, list[EpisodeRecord]] = {}
    for r in records:
        groups.setdefault(r.policy, []).append(r)
    return groups


def _intervals(groups: Sequence[Sequence[EpisodeRecord]]) -> dict[str, list[float]]:
    """95 % intervals of the means that Table I and the targets compare."""
    def of(key: str) -> list[float]:
        return list(mean_interval([[getattr(r, key) for r in g] for g in groups]))

    return {"success_rate": list(success_interval([[r.success for r in g] for g in groups])),
            "exploration_time_s_mean": of("exploration_time_s"),
            "path_length_m_mean": of("path_length_m"),
            "final_coverage_mean": of("final_coverage")}


def summarise(records: Sequence[EpisodeRecord], max_steps: int) -> dict[str, dict]:
    """The ``summary.json`` layout of DESIGN.md, per method, with ``ci95`` (95 % intervals over
    the method's policies and episodes), ``policies`` (their labels: training seeds, or ``[""]``
    for a baseline or a single policy file) and ``per_policy`` (each policy's own means)."""
    summary: dict[str, dict] = {}
    for method in dict.fromkeys(r.method for r in records):
        mine = [r for r in records if r.method == method]
        padded = np.array([(r.coverage_per_step + [r.coverage_per_step[-1]] * max_steps)
                           [:max_steps + 1] for r in mine])
        groups = by_policy(mine)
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
            "ci95": _intervals(list(groups.values())),
            "policies": list(groups),
            "per_policy": {label: {
                "episodes": len(g),
                "success_rate": float(np.mean([r.success for r in g])),
                "exploration_time_s_mean": float(np.mean([r.exploration_time_s for r in g])),
                "final_coverage_mean": float(np.mean([r.final_coverage for r in g])),
            } for label, g in groups.items()},
        }
    return summary


def table_markdown(summary: dict[str, dict]) -> str:
    """The paper's Table I layout: exploration time and path length (min/max/avg/std), success;
    then the 95 % intervals of the mean time and the success rate, and the policies pooled."""
    lines = [
        "| Method | Time min (s) | Time max (s) | Time avg (s) | Time std (s) | Path min (m) "
        "| Path max (m) | Path avg (m) | Path std (m) | Success (%) | Time avg 95% CI (s) "
        "| Success 95% CI (%) | Policies | Episodes |",
        "|---|" + "---:|" * 13,
    ]
    for method, s in summary.items():
        t, p = s["exploration_time_s"], s["path_length_m"]
        cells = [t["min"], t["max"], t["mean"], t["std"], p["min"], p["max"], p["mean"], p["std"]]
        time_low, time_high = s["ci95"]["exploration_time_s_mean"]
        low, high = s["ci95"]["success_rate"]
        lines.append(f"| {method} | " + " | ".join(f"{c:.2f}" for c in cells)
                     + f" | {100 * s['success_rate']:.1f} | {time_low:.1f}–{time_high:.1f} "
                     f"| {100 * low:.1f}–{100 * high:.1f} "
                     f"| {len(s['policies'])} | {s['episodes']} |")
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
