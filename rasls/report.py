"""``python -m rasls.report runs=<sweep or run dir> [out=<dir>] [window=10]``: the paper's Fig. 7
and a table from training runs.

Every folder below the given one that holds a ``history.json`` and a ``config.yaml`` of
``rasls.train`` is a run; runs are grouped by ``experiment_name``. Writes into ``out`` (default:
the given folder):

- ``fig7_explored_area.png``: the explored-area rate (coverage at episode end) per training
  episode, smoothed over ``window`` episodes, mean over seeds with a band of one standard
  deviation, one line per experiment (the paper's Fig. 7); beside it the decisions per training
  episode, smoothed the same way. Training episodes end when the office is explored, so the
  explored area saturates at the success coverage once a policy finishes its offices, and how
  many decisions it needs for that is where learning still shows;
- ``report.md`` and ``report.json``: per experiment, the seeds, episodes, final training
  coverage, success and decisions per episode (last ``window`` episodes; mean and std over
  seeds) and the last greedy evaluation.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from matplotlib.figure import Figure

from rasls.config import require, require_int, require_non_empty
from rasls.structured import EXIT_USAGE, REQUIRED, command
from rasls.training.run_files import CONFIG_FILE, HISTORY_FILE


@dataclass
class ReportArgs:
    """The keys of ``python -m rasls.report``."""

    runs: str = REQUIRED
    """A run folder of rasls.train, or a folder holding several (a sweep)."""
    out: str = ""
    """Output folder (empty: the runs folder)."""
    window: int = 10
    """Episodes the training curves are smoothed over (and the final figures averaged over)."""

    def __post_init__(self) -> None:
        require_int(self, 1, "window")
        require_non_empty(self, "runs")
        require(Path(self.runs).is_dir(), "ReportArgs", "runs", "no such folder", self.runs)


def find_runs(root: Path) -> list[dict[str, Any]]:
    """The runs under ``root`` (itself included): experiment, seed and logs of each."""
    runs = []
    for history_file in sorted(Path(root).rglob(HISTORY_FILE)):
        config_file = history_file.parent / CONFIG_FILE
        if not config_file.is_file():
            continue
        config = yaml.safe_load(config_file.read_text())
        logs = json.loads(history_file.read_text())
        runs.append({"dir": str(history_file.parent),
                     "experiment": config.get("experiment_name", "?"),
                     "seed": config.get("seed", 0),
                     "episodes": logs.get("episodes", []),
                     "evaluations": logs.get("evaluations", [])})
    return runs


def smoothed(values: Sequence[float], window: int) -> np.ndarray:
    """Trailing moving average (shorter at the start)."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return v
    csum = np.cumsum(np.insert(v, 0, 0.0))
    idx = np.arange(1, v.size + 1)
    lo = np.maximum(idx - window, 0)
    return (csum[idx] - csum[lo]) / (idx - lo)


EPISODE_CURVES = {"coverage": "explored-area rate", "length": "decisions per episode"}
"""The training-episode entries that :func:`plot_fig7` draws, with their axis labels."""


def experiment_curves(runs: list[dict[str, Any]], window: int,
                      key: str = "coverage") -> dict[str, np.ndarray]:
    """Per experiment: ``[seeds, episodes]`` the training episodes' ``key`` (``coverage`` at
    episode end or ``length`` in decisions) smoothed over ``window`` episodes, over the episodes
    all its seeds reached.

    Example:
        >>> runs = [{"experiment": "a", "episodes": [{"length": 4}, {"length": 2}]},
        ...         {"experiment": "a", "episodes": [{"length": 6}, {"length": 6}, {"length": 3}]}]
        >>> experiment_curves(runs, window=2, key="length")["a"].tolist()
        [[4.0, 3.0], [6.0, 6.0]]
    """
    curves: dict[str, list[np.ndarray]] = {}
    for run in runs:
        values = [e[key] for e in run["episodes"]]
        if values:
            curves.setdefault(run["experiment"], []).append(smoothed(values, window))
    out = {}
    for name, per_seed in curves.items():
        length = min(len(c) for c in per_seed)
        out[name] = np.stack([c[:length] for c in per_seed])
    return out


def last_episode_means(group: list[dict[str, Any]], key: str, window: int) -> list[float]:
    """Per run of ``group`` with episodes: the mean of ``key`` over its last ``window``
    training episodes.

    Example:
        >>> last_episode_means([{"episodes": [{"length": 9}, {"length": 5}, {"length": 3}]},
        ...                     {"episodes": []}], "length", window=2)
        [4.0]
    """
    return [float(np.mean([e[key] for e in r["episodes"][-window:]]))
            for r in group if r["episodes"]]


def summary_table(runs: list[dict[str, Any]], window: int) -> dict[str, dict[str, Any]]:
    table: dict[str, dict[str, Any]] = {}
    for name in sorted({r["experiment"] for r in runs}):
        group = [r for r in runs if r["experiment"] == name]
        evals = [r["evaluations"][-1]["eval_coverage"] for r in group if r["evaluations"]]
        row: dict[str, Any] = {"seeds": sorted(r["seed"] for r in group),
                               "episodes": [len(r["episodes"]) for r in group]}
        for key, values in (("train_coverage", last_episode_means(group, "coverage", window)),
                            ("train_success", last_episode_means(group, "success", window)),
                            ("train_decisions", last_episode_means(group, "length", window)),
                            ("eval_coverage", evals)):
            if values:
                row[key] = {"mean": float(np.mean(values)), "std": float(np.std(values))}
        table[name] = row
    return table


def table_markdown(table: dict[str, dict[str, Any]], window: int) -> str:
    def cell(row: dict[str, Any], key: str, digits: int = 3) -> str:
        v = row.get(key)
        return f"{v['mean']:.{digits}f} ± {v['std']:.{digits}f}" if v else "–"

    lines = [f"| experiment | seeds | episodes | train coverage (last {window}) | "
             f"train success (last {window}) | train decisions (last {window}) | "
             "last greedy eval coverage |",
             "|---|---|---|---:|---:|---:|---:|"]
    for name, row in table.items():
        lines.append(f"| {name} | {row['seeds']} | {row['episodes']} | "
                     f"{cell(row, 'train_coverage')} | {cell(row, 'train_success')} | "
                     f"{cell(row, 'train_decisions', 1)} | {cell(row, 'eval_coverage')} |")
    return "\n".join(lines) + "\n"


def plot_fig7(curves: dict[str, dict[str, np.ndarray]], out_png: Path, window: int) -> Path:
    """Draw :data:`EPISODE_CURVES` side by side from ``curves[key]`` (as
    :func:`experiment_curves` returns them): per experiment the mean over seeds with a band of
    one standard deviation."""
    fig = Figure(figsize=(11, 4))
    axes = fig.subplots(1, len(EPISODE_CURVES))
    legend_at = {"coverage": "lower right", "length": "upper right"}
    for ax, (key, label) in zip(axes, EPISODE_CURVES.items(), strict=True):
        for name, values in sorted(curves[key].items()):
            x = np.arange(1, values.shape[1] + 1)
            mean, std = values.mean(axis=0), values.std(axis=0)
            seeds = values.shape[0]
            ax.plot(x, mean, label=f"{name} ({seeds} seed{'s' if seeds != 1 else ''})")
            ax.fill_between(x, mean - std, mean + std, alpha=0.2)
        ax.set(xlabel="training episode", ylabel=f"{label} (mean of {window})")
        ax.set_ylim(bottom=0)
        ax.legend(loc=legend_at[key])
    axes[0].set_ylim(top=1.02)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    return out_png


def report(root: Path, out: Path, window: int) -> dict[str, Any]:
    runs = find_runs(root)
    if not runs:
        raise ValueError(f"{root}: no training runs (folders with history.json and "
                         f"config.yaml) below it")
    out.mkdir(parents=True, exist_ok=True)
    table = summary_table(runs, window)
    curves = {key: experiment_curves(runs, window, key) for key in EPISODE_CURVES}
    plot_fig7(curves, out / "fig7_explored_area.png", window)
    (out / "report.md").write_text(table_markdown(table, window))
    (out / "report.json").write_text(json.dumps(table, indent=2) + "\n")
    return table


@command(ReportArgs, "rasls.report", __doc__)
def main(args: ReportArgs) -> int:
    root = Path(args.runs)
    out = Path(args.out) if args.out else root
    try:
        table = report(root, out, args.window)
    except ValueError as err:
        print(f"rasls.report: {err}", file=sys.stderr)
        return EXIT_USAGE
    print(table_markdown(table, args.window), end="")
    print(f"wrote {out / 'fig7_explored_area.png'}, {out / 'report.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
