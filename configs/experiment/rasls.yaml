# @package _global_
# The full method: semantic feature, layout-match, differential-map reward, penalties.
experiment_name: rasls
collector:
  total_frames: 12000
optim:
  eval_every_batches: 25
  checkpoint_every_batches: 25
