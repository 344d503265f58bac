# @package _global_
# The paper's hyperparameters: value lr 1e-5, temperature lr 1e-4, 64-step training
# episodes, 32-step evaluation episodes, the paper's graph (900 candidates, decisions among the 20
# nearest neighbours: chain=paper), the paper-sized network.
defaults:
  - override /model: paper
  - override /chain: paper
experiment_name: paper
env:
  world:
    episode:
      max_decision_steps: 64
  chain:
    # The paper's travel term: the path so far, charged at every decision.
    travel_reading: episode
    travel_scale: 0.03
optim:
  value_lr: 1.0e-5
  alpha_lr: 1.0e-4
  eval_max_decision_steps: 32
collector:
  total_frames: 200000
