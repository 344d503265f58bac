# @package _global_
# The ARiADNE baseline: its four node features (x, y, utility, visited) and the
# frontier-count reward in place of the differential-map and layout terms.
experiment_name: ariadne
env:
  chain:
    semantics: false
    map_reward_scale: 0.0
    layout_alpha: 0.0
    frontier_reward_scale: 0.01
collector:
  total_frames: 12000
optim:
  eval_every_batches: 25
  checkpoint_every_batches: 25
