# @package _global_
# The paper's hyperparameters: value lr 1e-5, temperature lr 1e-4, 64-step training
# episodes, 32-step evaluation episodes, 900 candidate nodes, the paper-sized network.
defaults:
  - override /model: paper
experiment_name: paper
env:
  world:
    episode:
      max_decision_steps: 64
  chain:
    lattice_rows: 30
    lattice_cols: 30
optim:
  value_lr: 1.0e-5
  alpha_lr: 1.0e-4
  eval_max_decision_steps: 32
collector:
  total_frames: 200000
