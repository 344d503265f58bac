# @package _global_
# What the README's first command runs: a short CPU training on the embedded scenes
# (about 10-15 minutes on 2 cores), a learning-curve PNG and a printed summary.
experiment_name: default
optim:
  replay_capacity: 4096
