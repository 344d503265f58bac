"""``python -m rasls.train``: train the RASLS policy (Hydra configs in ``configs/``).

    python -m rasls.train                                   # the short default CPU run
    python -m rasls.train experiment=rasls seed=1           # the full method
    python -m rasls.train -m experiment=rasls,no_semantics seed=0,1,2   # an ablation sweep
    python -m rasls.train resume=runs/rasls/20261213-101500  # continue a killed run
    python -m rasls.train resume=runs/rasls/20261213-101500 collector.total_frames=8192  # extend
    python -m rasls.train collector=ray collector.ray.address=auto   # collect on a Ray cluster

A run writes ``runs/<experiment>/<timestamp>/`` (in a sweep ``<sweep folder>/<experiment>_seed
<seed>/``), created only once the config is valid: ``config.yaml`` (the resolved config),
``logs/`` (CSV, and TensorBoard when installed), ``checkpoints/``, ``history.json``,
``learning_curve.png`` and ``summary.json``, and prints the summary.

``resume=`` continues from the run's saved config. Overrides given with it that equal the saved
values change nothing; those of :data:`SAFE_ON_RESUME` (extending ``collector.total_frames``,
the collector backend and its Ray settings, logging, evaluation and checkpoint cadence,
``device``, ``threads``) are applied, written into
``config.yaml`` and recorded in ``resumes.yaml`` (one entry per resume); any other is refused
with a message naming it (exit code 2).

Every key is typed by :class:`rasls.training.config.TrainSettings` (Hydra's structured config):
``--help`` lists them with their defaults; a refused key or value, at composition or in a range
check, exits with code 2 before any run folder exists.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import hydra
import yaml
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from rasls.config import WORLD_PROFILES, ConfigError
from rasls.configs import group_options
from rasls.structured import EXIT_USAGE
from rasls.training.config import (
    WORLD_PROFILE_GROUP,
    TrainSettings,
    register_schema,
    settings_from,
)
from rasls.training.run_files import CONFIG_FILE, RESUMES_FILE

if TYPE_CHECKING:
    from rasls.training.checkpoint import Counters

RUN_STAMP = "%Y%m%d-%H%M%S"
"""``time.strftime`` format of a new run folder's name."""
SAFE_ON_RESUME = ("collector.total_frames", "collector.start_method", "collector.backend",
                  "collector.ray.", "device", "threads",
                  "logger.", "optim.eval_every_batches", "optim.eval_episodes",
                  "optim.eval_max_decision_steps", "optim.checkpoint_every_batches",
                  "optim.keep_checkpoints")
"""Keys (or, ending in ``.``, groups of keys) that a resumed run may change."""
_ABSENT = object()


def _lookup(config: dict[str, Any], key: str) -> Any:
    """The value at the dotted ``key`` of a nested mapping, or ``_ABSENT``."""
    node: Any = config
    for part in key.replace("/", ".").split("."):
        if not isinstance(node, dict) or part not in node:
            return _ABSENT
        node = node[part]
    return node


def _assign(config: dict[str, Any], key: str, value: Any) -> None:
    *parents, last = key.split(".")
    node = config
    for part in parents:
        node = node.setdefault(part, {})
    node[last] = value


def _safe_on_resume(key: str) -> bool:
    return any(key == safe or (safe.endswith(".") and key.startswith(safe))
               for safe in SAFE_ON_RESUME)


def resume_config(saved: dict[str, Any], composed: dict[str, Any], overrides: Sequence[str]
                  ) -> tuple[dict[str, Any], dict[str, Any]]:
    """The saved config of a resumed run with the command line's ``overrides`` applied, and the
    applied ones (key -> value). ``composed`` is the config Hydra composed with them; an
    override whose value equals the saved one is a no-op; one that changes a key outside
    :data:`SAFE_ON_RESUME`, or a config group (``experiment=...``), raises ConfigError.

    A slot-design key that the saved config lacks (a run begun before the key existed) keeps
    the value the run was trained with (:func:`~rasls.models.saved.with_legacy_chain`), not
    today's default, so that the resumed run goes on with the design its checkpoint learned."""
    from rasls.models.saved import with_legacy_chain

    config = copy.deepcopy(saved)
    if isinstance(_lookup(config, "env.chain"), dict):
        config["env"]["chain"] = with_legacy_chain(config["env"]["chain"])
    applied: dict[str, Any] = {}
    refused: list[str] = []
    for override in OverridesParser.create().parse_overrides(list(overrides)):
        key = override.key_or_group
        if key == "resume" or key.split(".")[0].split("/")[0] == "hydra":
            continue
        asked, before = _lookup(composed, key), _lookup(config, key)
        if asked is not _ABSENT and asked == before:
            continue
        if asked is not _ABSENT and not override.is_delete() and _safe_on_resume(key):
            applied[key] = asked
        else:
            refused.append(f"{key} (saved {None if before is _ABSENT else before!r}, "
                           f"asked {override.input_line!r})")
    if refused:
        raise ConfigError(f"resume: cannot change {', '.join(refused)} when resuming a run; "
                          f"a resumed run may change only {list(SAFE_ON_RESUME)}")
    for key, value in applied.items():
        _assign(config, key, value)
    return config, applied


def _write_yaml(path: Path, value: Any) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(yaml.safe_dump(value, sort_keys=False))
    tmp.replace(path)


def _record_resume(run_dir: Path, config: dict[str, Any], applied: dict[str, Any],
                   folder: Path, counters: Counters) -> None:
    """Say what was resumed; write the applied overrides into the run folder."""
    print(f"rasls.train: resumed {run_dir} from checkpoint {folder.name}: {counters.frames} "
          f"frames, {counters.episodes} episodes, {counters.batches} batches, "
          f"{counters.updates} updates", file=sys.stderr)
    if applied:
        _write_yaml(run_dir / CONFIG_FILE, {**config, "resume": None})
    path = run_dir / RESUMES_FILE
    resumes = (yaml.safe_load(path.read_text()) or []) if path.is_file() else []
    resumes.append({"time": time.strftime("%Y-%m-%dT%H:%M:%S"), "checkpoint": folder.name,
                    "frames": counters.frames, "episodes": counters.episodes,
                    "overrides": applied})
    _write_yaml(path, resumes)


def run(config: dict[str, Any], run_dir: Path, overrides: Sequence[str] = ()
        ) -> dict[str, Any]:
    """Train with the resolved ``config`` into ``run_dir`` (created once the config is valid
    and, with ``collector.backend=ray``, once the Ray cluster is reached and can host the
    collectors); returns the run's summary. With ``resume``, ``overrides`` (the command
    line's) are checked against the saved config (:func:`resume_config`)."""
    from rasls.training.checkpoint import CheckpointError

    on_resume = None
    if config.get("resume"):
        resume_dir = Path(config["resume"])
        saved = resume_dir / CONFIG_FILE
        if not saved.is_file():
            raise CheckpointError(f"resume={resume_dir}: no {CONFIG_FILE} there (not a run "
                                  f"folder of rasls.train)")
        effective, applied = resume_config(yaml.safe_load(saved.read_text()), config, overrides)
        config = {**effective, "resume": str(resume_dir)}
        run_dir = resume_dir
        on_resume = functools.partial(_record_resume, run_dir,
                                      {k: v for k, v in config.items() if k != "resume"},
                                      applied)
    from rasls.training.curves import plot_learning_curve, summarise_run
    from rasls.training.loop import train

    settings = settings_from(config)
    with contextlib.ExitStack() as cluster:
        if settings.collector.backend == "ray":  # reach the cluster before the folder exists
            from rasls.training.ray_collector import ray_runtime

            cluster.enter_context(ray_runtime(settings.collector))
        run_dir.mkdir(parents=True, exist_ok=True)
        if settings.resume is None:
            _write_yaml(run_dir / CONFIG_FILE, {**config, "resume": None})
        result = train(settings, run_dir, {k: v for k, v in config.items() if k != "resume"},
                       on_resume=on_resume)
    summary = summarise_run(result)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot_learning_curve(result.history, result.evaluations, run_dir / "learning_curve.png",
                        title=settings.experiment_name)
    return summary


def new_run_dir(config: dict[str, Any]) -> Path:
    """The folder of a new run (not created): ``<out_root>/<experiment>/<timestamp>``, or in a
    sweep (``-m``) ``<Hydra's sweep folder>/<experiment>_seed<seed>``."""
    hydra_config = HydraConfig.get()
    name = str(config.get("experiment_name"))
    if hydra_config.mode == RunMode.MULTIRUN:
        return Path(hydra_config.sweep.dir) / f"{name}_seed{config.get('seed')}"
    return Path(str(config.get("out_root"))) / name / time.strftime(RUN_STAMP)


USAGE = """usage: python -m rasls.train [-m] [key=value ...] [experiment=<name>] [resume=<run dir>]

Trains the RASLS policy (Hydra: configs/ of the package; -m sweeps comma-separated values).
Experiments (configs/experiment/): {experiments}.
Sensing profiles (the config group world, applied before env.world.* keys): {profiles}.
Decision slots (the config group chain, applied before env.chain.* keys): {chains}."""
_task_started = False
"""Whether Hydra got as far as the task (a failure before it is a refused configuration)."""


@hydra.main(version_base="1.3", config_path="pkg://rasls.configs", config_name="config")
def _hydra_main(cfg: DictConfig) -> None:
    global _task_started
    _task_started = True
    from rasls.training.checkpoint import CheckpointError

    config = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(config, dict)
    try:
        summary = run(config, new_run_dir(config), list(HydraConfig.get().overrides.task))
    except (ConfigError, CheckpointError) as err:
        print(f"rasls.train: {err}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from err
    print(json.dumps(summary, indent=2))


def experiments() -> list[str]:
    """The experiment names ``experiment=`` takes: the files of ``configs/experiment/``."""
    return group_options("experiment")


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m rasls.train``: ``--help`` lists every key; Hydra runs the rest (its own
    options: ``--hydra-help``). A configuration Hydra refuses while composing exits with 2."""
    from rasls.structured import HELP_WORDS, help_text, quiet_libraries

    args = list(sys.argv[1:] if argv is None else argv)
    if any(a in HELP_WORDS for a in args):
        usage = USAGE.format(experiments=", ".join(experiments()),
                             profiles=", ".join(WORLD_PROFILES),
                             chains=", ".join(group_options("chain")))
        print(help_text(TrainSettings, usage, profile_words={"env.world": WORLD_PROFILE_GROUP}),
              end="")
        return
    quiet_libraries()
    register_schema()
    sys.argv = [sys.argv[0], *args]
    try:
        _hydra_main()
    except SystemExit as exit_:
        if exit_.code not in (0, None) and not _task_started:
            raise SystemExit(EXIT_USAGE) from None
        raise


if __name__ == "__main__":
    main()
