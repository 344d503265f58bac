# Root config of `python -m rasls.train`. Groups hold one concern each; an experiment
# (configs/experiment/*.yaml) overrides across groups. Units are in the key names.
defaults:
  - rasls_train_schema
  - env: office
  # Decision slots at env.chain (reach_unvisited | reach | reach_path | paper): the graph and
  # what one decision can choose.
  - chain: reach_unvisited
  # Sensing profile at env.world (realistic | clean; stored by rasls.training.config): noise of
  # the lidar and the detector; env.world.* overrides apply after it.
  - world: realistic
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
# Learner device: cpu | cuda | cuda:N | auto (a GPU when there is one); workers act on CPU.
device: cpu
# Output folder: runs/<experiment>/<timestamp>/ under out_root (relative to the launch folder).
out_root: runs
# A run folder to continue from its last checkpoint (same counters, its saved config; overrides
# of total frames, logging, evaluation and checkpoint cadence, device and threads are applied
# and recorded in resumes.yaml, others refused).
resume: null
# Torch threads of the training process (the collector workers use one each).
threads: 1

hydra:
  # rasls.train creates the run folder itself once the config is valid (a refused config
  # leaves none): <out_root>/<experiment>/<timestamp>/, in a sweep <sweep dir>/<experiment>_seed
  # <seed>/; a resumed run continues in its own folder. Hydra's job folder is therefore the
  # launch folder (the sweep folder in a sweep), and rasls.train saves the resolved config.
  output_subdir: null
  run:
    dir: .
  sweep:
    dir: ${out_root}/sweeps/${now:%Y%m%d-%H%M%S}
    subdir: .
  job:
    chdir: false
