"""``python -m rasls.train``: train the RASLS policy (Hydra configs in ``configs/``).

    python -m rasls.train                                   # the short default CPU run
    python -m rasls.train experiment=rasls seed=1           # the full method
    python -m rasls.train -m experiment=rasls,no_semantics seed=0,1,2   # an ablation sweep
    python -m rasls.train resume=runs/rasls/20261213-101500  # continue a killed run

A run writes ``runs/<experiment>/<timestamp>/``: ``config.yaml`` (the resolved config),
``logs/`` (CSV, and TensorBoard when installed), ``checkpoints/``, ``history.json``,
``learning_curve.png`` and ``summary.json``, and prints the summary.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import hydra
import yaml
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from rasls.config import ConfigError
from rasls.training.checkpoint import CheckpointError
from rasls.training.config import TrainSettings
from rasls.training.curves import plot_learning_curve, summarise_run
from rasls.training.loop import train
from rasls.training.run_files import CONFIG_FILE

# ``hydra.run.dir``: the resumed run's own folder, else a new timestamped one.
if not OmegaConf.has_resolver("rasls_run_dir"):
    OmegaConf.register_new_resolver("rasls_run_dir", lambda resume, fresh: resume or fresh)


def run(config: dict[str, Any], run_dir: Path) -> dict[str, Any]:
    """Train with the resolved ``config`` into ``run_dir``; returns the run's summary."""
    if config.get("resume"):
        resume_dir = Path(config["resume"])
        saved = resume_dir / CONFIG_FILE
        if not saved.is_file():
            raise CheckpointError(f"resume={resume_dir}: no {CONFIG_FILE} there (not a run "
                                  f"folder of rasls.train)")
        config = {**yaml.safe_load(saved.read_text()), "resume": str(resume_dir)}
        run_dir = resume_dir
    settings = TrainSettings.from_dict(config)
    run_dir.mkdir(parents=True, exist_ok=True)
    if settings.resume is None:
        (run_dir / CONFIG_FILE).write_text(yaml.safe_dump({**config, "resume": None},
                                                          sort_keys=False))
    result = train(settings, run_dir, {k: v for k, v in config.items() if k != "resume"})
    summary = summarise_run(result)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot_learning_curve(result.history, result.evaluations, run_dir / "learning_curve.png",
                        title=settings.experiment_name)
    return summary


@hydra.main(version_base="1.3", config_path="pkg://rasls.configs", config_name="config")
def main(cfg: DictConfig) -> None:
    config = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(config, dict)
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        summary = run(config, run_dir)
    except (ConfigError, CheckpointError) as err:
        print(f"rasls.train: {err}", file=sys.stderr)
        raise SystemExit(2) from err
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
