# @package _global_
# What the README's first command runs: a short CPU training on procedural offices
# (9 min 56 s measured on 2 cores), a learning-curve PNG and a printed summary.
experiment_name: default
collector:
  total_frames: 4096
optim:
  replay_capacity: 4096
