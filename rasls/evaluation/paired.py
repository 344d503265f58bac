"""Methods compared episode by episode with a reference method, over one or several evaluations.

Every method of an evaluation runs the same seeded episodes (episode ``e`` of a scene is seeded
``seed + e`` for all methods), so the difference of two methods is best measured on each episode
and then averaged: the scene's size and the episode's noise, which spread the times far more
than the methods do, cancel. :func:`paired_comparison` does that for the exploration time, the
success and the path length: for each method and each of its policies (training seeds), the
difference from the reference's run of the same scene, episode and seed (its mean over its
policies, when it has several); the mean over all of a
method's paired episodes, with the 95 % cluster-bootstrap interval over its policies and
episodes (:mod:`rasls.evaluation.intervals`); and in how many episodes it was faster.

The episodes may come from several evaluations (``episodes.csv`` files): one that ran the
baselines and the first seeds, another that ran a later seed on the same scenes and seeds.
:func:`join_episodes` merges them, keeping an episode that two files both hold once when they
agree and refusing them when they do not; a probe's policy, evaluated under its method's name,
can be given a name of its own, and a policy label (:func:`as_variant`).

Example (times in seconds; the learned method is 10 s faster in one episode and 30 s slower in
the other):
    >>> from rasls.evaluation.episodes import EpisodeRecord
    >>> def run(method, scene, time_s, policy=""):
    ...     return EpisodeRecord(method=method, scene=scene, episode=0, seed=0, success=True,
    ...                          crashed=False, final_coverage=0.96, decision_steps=9,
    ...                          exploration_time_s=time_s, path_length_m=time_s / 5,
    ...                          collisions=0, planning_ms_per_decision=1.0, policy=policy)
    >>> records = [run("frontier", "a", 100.0), run("frontier", "b", 200.0),
    ...            run("rasls", "a", 90.0), run("rasls", "b", 230.0)]
    >>> row = paired_comparison(records, "frontier")["rasls"]
    >>> row["time_s_difference"]["mean"], row["faster"], row["paired_episodes"]
    (10.0, 1, 2)
"""

from __future__ import annotations

import csv
import dataclasses
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rasls.evaluation.episodes import EPISODES_FILE, EpisodeRecord
from rasls.evaluation.intervals import mean_interval, success_interval
from rasls.evaluation.methods import LEARNED
from rasls.evaluation.summary import by_policy

EpisodeKey = tuple[str, str, str, int]
"""``(method, policy, scene, episode)``: one run of one policy in one seeded episode."""
AGREEING_FIELDS = ("seed", "success", "exploration_time_s", "path_length_m", "decision_steps")
"""What two files must agree on to hold the same episode."""
PAIRED_REFERENCE = "frontier"
"""The method an evaluation compares the others with, when it holds it and another method."""
PAIRED_TABLE_FILE = "paired.md"
PAIRED_FILE = "paired.json"


def episode_key(record: EpisodeRecord) -> EpisodeKey:
    return record.method, record.policy, record.scene, record.episode


def read_episodes(path: str | Path) -> list[EpisodeRecord]:
    """The records of an ``episodes.csv`` of :mod:`rasls.evaluate`, or of the ``episodes.csv``
    in the evaluation folder ``path``.

    Raises:
        ValueError: no such file, a malformed row (naming the file, line and column), or one
            episode written twice.
    """
    path = Path(path)
    if path.is_dir():
        path = path / EPISODES_FILE
    if not path.is_file():
        raise ValueError(f"{path}: no such file (give an evaluation folder of rasls.evaluate or "
                         f"its episodes.csv)")
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    records, lines = [], {}
    for line, row in enumerate(rows, start=2):  # line 1 is the header
        record = EpisodeRecord.from_csv_row(row, f"{path}, line {line}")
        key = episode_key(record)
        if key in lines:
            raise ValueError(f"{path}: lines {lines[key]} and {line} both hold episode {key}")
        lines[key] = line
        records.append(record)
    if not records:
        raise ValueError(f"{path}: no episodes")
    return records


def as_variant(records: Sequence[EpisodeRecord], name: str, where: str) -> list[EpisodeRecord]:
    """``records`` with their one learned method (:data:`~rasls.evaluation.methods.LEARNED`)
    renamed ``name``: a probe's policy, evaluated as ``rasls``, compared as a variant of its
    own beside (or against) the method it varies. The baselines keep their names. A name
    written ``<name>/<policy>`` also labels that method's policy ``policy``, so that probes
    of one design evaluated one seed at a time join as the seeds of one method.

    Raises:
        ValueError: ``where`` (the evaluation) holds no learned method or several, or the
            name or the policy label is empty.

    Example:
        >>> from rasls.evaluation.episodes import EpisodeRecord
        >>> probe = EpisodeRecord(method="rasls", scene="a", episode=0, seed=0, success=True,
        ...                       crashed=False, final_coverage=0.96, decision_steps=9,
        ...                       exploration_time_s=90.0, path_length_m=20.0, collisions=0,
        ...                       planning_ms_per_decision=1.0)
        >>> (renamed,) = as_variant([probe], "rasls_budget/seed1", "probe")
        >>> renamed.method, renamed.policy
        ('rasls_budget', 'seed1')
    """
    name, labelled, policy = name.partition("/")
    if not name or (labelled and not policy):
        raise ValueError(f"{where}: a variant is named '<name>' or '<name>/<policy>', got "
                         f"'{name}{labelled}{policy}'")
    learned = sorted({r.method for r in records} & set(LEARNED))
    if len(learned) != 1:
        raise ValueError(f"{where}: naming its method '{name}' needs exactly one learned method "
                         f"in it, found {learned or 'none'}")
    renamed = {"method": name, **({"policy": policy} if policy else {})}
    return [dataclasses.replace(r, **renamed) if r.method in LEARNED else r for r in records]


def join_episodes(paths: Sequence[str | Path], variants: Sequence[str | None] | None = None,
                  ) -> list[EpisodeRecord]:
    """The episodes of every file in ``paths`` (see :func:`read_episodes`), in order; an
    episode that several files hold is kept once. ``variants``, one per path, renames the
    method of that evaluation (:func:`as_variant`; ``None`` keeps its names).

    Raises:
        ValueError: as :func:`read_episodes` and :func:`as_variant`, or two files that hold the
            same episode with different figures (naming both files, the episode and the first
            field that differs).
    """
    if not paths:
        raise ValueError("join_episodes: no evaluation given")
    variants = list(variants) if variants is not None else [None] * len(paths)
    if len(variants) != len(paths):
        raise ValueError(f"join_episodes: {len(variants)} variant names for {len(paths)} "
                         f"evaluations")
    joined: dict[EpisodeKey, tuple[EpisodeRecord, Path]] = {}
    for path, variant in zip(paths, variants, strict=True):
        records = read_episodes(path)
        if variant:
            records = as_variant(records, variant, str(path))
        for record in records:
            key = episode_key(record)
            if key not in joined:
                joined[key] = (record, Path(path))
                continue
            kept, source = joined[key]
            for name in AGREEING_FIELDS:
                if getattr(kept, name) != getattr(record, name):
                    raise ValueError(
                        f"{source} and {path} both hold episode {key} but disagree on {name} "
                        f"({getattr(kept, name)} against {getattr(record, name)}): they ran other "
                        f"scenes, seeds or settings, or other policies under the same label")
    return [record for record, _ in joined.values()]


def _mean_with_interval(values_by_policy: dict[str, list[float]]) -> dict[str, float]:
    groups = list(values_by_policy.values())
    low, high = mean_interval(groups)
    return {"mean": float(np.mean(np.concatenate(groups))), "low": low, "high": high}


Pairs = dict[str, list[tuple[EpisodeRecord, list[EpisodeRecord]]]]
"""Per policy, each of its episodes with the reference's runs of the same episode."""


def _reference_mean(runs: list[EpisodeRecord], name: str) -> float:
    return float(np.mean([float(getattr(r, name)) for r in runs]))


def _differences(pairs: Pairs, name: str) -> dict[str, list[float]]:
    """Per policy, ``name`` of each episode less the reference's mean ``name`` of it."""
    return {policy: [float(getattr(mine, name)) - _reference_mean(theirs, name)
                     for mine, theirs in episodes] for policy, episodes in pairs.items()}


def paired_comparison(records: Iterable[EpisodeRecord], reference: str) -> dict[str, dict]:
    """Per method (all but ``reference``, in order of first appearance): its own figures and
    its differences from ``reference`` episode by episode.

    Each entry holds ``policies``, ``episodes``, ``success_rate`` and ``time_s`` (mean with the
    95 % interval over policies and episodes), ``path_m``, ``decisions`` (means), and, over the
    episodes that the reference ran with the same scene, episode and seed,
    ``paired_episodes``, ``time_s_difference`` and ``path_m_difference`` (mean, low, high; the
    method minus the reference), ``success_difference`` (the same, as a share of episodes),
    ``faster`` (episodes with a shorter time) and ``per_policy`` (over each policy's paired
    episodes: their number, its mean time, its mean time difference, its success rate). A
    reference with several policies (training seeds) counts with its mean over them on each
    episode. A method none of whose episodes the reference ran has ``paired_episodes`` 0 and no
    differences.

    Raises:
        ValueError: ``reference`` is not among the records.
    """
    records = list(records)
    methods = list(dict.fromkeys(r.method for r in records))
    # A canonical order, so that the bootstrap's draws do not depend on the order in which
    # the workers finished the episodes.
    records.sort(key=lambda r: (r.scene, r.episode, r.seed))
    if reference not in methods:
        raise ValueError(f"paired_comparison: the reference method '{reference}' is not among "
                         f"the episodes (methods: {', '.join(methods)})")
    base: dict[tuple[str, int, int], list[EpisodeRecord]] = {}
    for r in records:
        if r.method == reference:
            base.setdefault((r.scene, r.episode, r.seed), []).append(r)
    result: dict[str, dict] = {}
    for method in methods:
        if method == reference:
            continue
        mine = [r for r in records if r.method == method]
        groups = by_policy(mine)
        row: dict[str, Any] = {
            "policies": list(groups), "episodes": len(mine),
            "success_rate": {"mean": float(np.mean([r.success for r in mine])),
                             **dict(zip(("low", "high"), success_interval(
                                 [[r.success for r in g] for g in groups.values()]),
                                        strict=True))},
            "time_s": _mean_with_interval({p: [r.exploration_time_s for r in g]
                                           for p, g in groups.items()}),
            "path_m": float(np.mean([r.path_length_m for r in mine])),
            "decisions": float(np.mean([r.decision_steps for r in mine])),
        }
        pairs: Pairs = {p: [(r, base[(r.scene, r.episode, r.seed)]) for r in g
                            if (r.scene, r.episode, r.seed) in base]
                        for p, g in groups.items()}
        pairs = {p: v for p, v in pairs.items() if v}
        row["paired_episodes"] = sum(len(v) for v in pairs.values())
        if pairs:
            time_difference = _differences(pairs, "exploration_time_s")
            row["time_s_difference"] = _mean_with_interval(time_difference)
            row["path_m_difference"] = _mean_with_interval(_differences(pairs, "path_length_m"))
            row["success_difference"] = _mean_with_interval(_differences(pairs, "success"))
            row["faster"] = sum(r.exploration_time_s < _reference_mean(b, "exploration_time_s")
                                for v in pairs.values() for r, b in v)
            row["per_policy"] = {p: {
                "episodes": len(v),
                "time_s": float(np.mean([r.exploration_time_s for r, _ in v])),
                "time_s_difference": float(np.mean(time_difference[p])),
                "success_rate": float(np.mean([r.success for r, _ in v])),
            } for p, v in pairs.items()}
        result[method] = row
    return result


def _span(figure: dict[str, float], scale: float = 1.0, signed: bool = True) -> str:
    sign = "+" if signed else ""
    return (f"{scale * figure['mean']:{sign}.1f} ({scale * figure['low']:{sign}.1f}.."
            f"{scale * figure['high']:{sign}.1f})")


def pairs_with_reference(summary: dict[str, dict]) -> bool:
    """Whether an evaluation (its ``summary``, keyed by method) compares its methods with
    :data:`PAIRED_REFERENCE`: it holds that method and another."""
    return PAIRED_REFERENCE in summary and len(summary) > 1


def write_paired(out: Path, comparison: dict[str, dict], reference: str,
                 **extra: object) -> tuple[Path, Path]:
    """Write :data:`PAIRED_TABLE_FILE` (:func:`paired_markdown`) and :data:`PAIRED_FILE`
    (``{"reference", **extra, "methods": comparison}``) into ``out``; returns both paths."""
    table, data = out / PAIRED_TABLE_FILE, out / PAIRED_FILE
    table.write_text(paired_markdown(comparison, reference))
    data.write_text(json.dumps({"reference": reference, **extra, "methods": comparison},
                               indent=2) + "\n")
    return table, data


def paired_markdown(comparison: dict[str, dict], reference: str) -> str:
    """A table of :func:`paired_comparison`: one row per method, then one per policy where a
    method has several."""
    lines = [
        f"| method | policies | episodes | success % (95 % CI) | mean time, s (95 % CI) "
        f"| mean path (m) | decisions | paired with {reference} | time − {reference}, s (95 % CI) "
        f"| success − {reference}, points (95 % CI) | faster |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for method, row in comparison.items():
        paired = row["paired_episodes"]
        cells = [method, str(len(row["policies"])), str(row["episodes"]),
                 _span(row["success_rate"], 100, signed=False),
                 _span(row["time_s"], signed=False), f"{row['path_m']:.1f}",
                 f"{row['decisions']:.1f}", str(paired)]
        if paired:
            cells += [_span(row["time_s_difference"]), _span(row["success_difference"], 100),
                      f"{row['faster']} of {paired}"]
        else:
            cells += ["–", "–", "–"]
        lines.append("| " + " | ".join(cells) + " |")
        if len(row.get("per_policy", {})) > 1:
            for policy, figures in row["per_policy"].items():
                lines.append(f"| {method}, {policy} | 1 | {figures['episodes']} "
                             f"| {100 * figures['success_rate']:.1f} "
                             f"| {figures['time_s']:.1f} | | | "
                             f"| {figures['time_s_difference']:+.1f} | | |")
    return "\n".join(lines) + "\n"
