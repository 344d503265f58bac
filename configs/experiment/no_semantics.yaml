# @package _global_
# The paper's ablation: no semantic node feature, no layout-match reward.
experiment_name: no_semantics
env:
  chain:
    semantics: false
collector:
  total_frames: 12000
optim:
  eval_every_batches: 25
  checkpoint_every_batches: 25
