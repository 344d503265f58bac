# Root config of `python -m rasls.train`. Groups hold one concern each; an experiment
# (configs/experiment/*.yaml) overrides across groups. Units are in the key names.
defaults:
  - env: office
  - model: cpu
  - loss: masked_sac
  - collector: two_workers
  - optim: adam
  - logger: csv
  - experiment: default
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none
  - _self_

seed: 0
device: cpu
# Output folder: runs/<experiment>/<timestamp>/ under out_root (relative to the launch folder).
out_root: runs
# A run folder to continue from its last checkpoint (same counters, same config).
resume: null
# Torch threads of the training process (the collector workers use one each).
threads: 1

hydra:
  # A resumed run continues in its own folder; rasls.train saves the resolved config itself.
  output_subdir: null
  run:
    dir: ${rasls_run_dir:${resume},${out_root}/${experiment_name}/${now:%Y%m%d-%H%M%S}}
  sweep:
    dir: ${out_root}/sweeps/${now:%Y%m%d-%H%M%S}
    subdir: ${experiment_name}_seed${seed}
  job:
    chdir: false
