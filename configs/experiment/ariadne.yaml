# @package _global_
# The ARiADNE baseline: its four node features (x, y, utility, visited), the
# frontier-count reward in place of the differential-map and layout terms, and ARiADNE's
# finishing bonus (+20 against 1/50 per frontier cell there: 10 at 0.01 here).
experiment_name: ariadne
env:
  chain:
    semantics: false
    map_reward_scale: 0.0
    layout_alpha: 0.0
    frontier_reward_scale: 0.01
    finish_bonus: 10.0
collector:
  total_frames: 12000
optim:
  eval_every_batches: 25
  checkpoint_every_batches: 25
