"""Evaluation of exploration methods side by side: methods, episodes, summaries, the runner.

The command line is :mod:`rasls.evaluate`.
"""

from rasls.evaluation.episodes import EpisodeRecord, run_episode
from rasls.evaluation.methods import (
    BASELINES,
    LEARNED,
    METHODS,
    Method,
    MethodError,
    UnknownMethodError,
    resolve_checkpoints,
)
from rasls.evaluation.runner import EpisodeFailed, EpisodeTask, evaluate
from rasls.evaluation.summary import plot_coverage, summarise, table_markdown

__all__ = ["BASELINES", "LEARNED", "METHODS", "EpisodeFailed", "EpisodeRecord", "EpisodeTask",
           "Method", "MethodError", "UnknownMethodError", "evaluate", "plot_coverage",
           "resolve_checkpoints", "run_episode", "summarise", "table_markdown"]
