env:
  train_scenes: procedural
  eval_scenes: val
  procedural:
    layouts:
    - grid
    - l_corridor
    - open_plan
    - hallway
    - ring
    - l_u_floor
    - crowded
    size_m:
    - 6.0
    - 16.0
    density:
    - 0.2
    - 0.9
  world:
    slam:
      backend: pose_graph
    episode:
      max_decision_steps: 64
      episodes_per_scene: 5
  chain:
    lattice_rows: 30
    lattice_cols: 30
    neighbours: 20
    semantics: true
    map_reward_scale: 1.0
    map_reward_threshold: 0.18
    layout_alpha: 1.0
    layout_depth: 3
    travel_scale: 0.01
    collision_penalty: -20.0
    frontier_reward_scale: 0.0
model:
  preset: cpu
loss:
  gamma: 0.99
  target_update_tau: 0.005
  target_entropy: auto
  target_entropy_weight: 0.5
  alpha_init: 0.2
  target_encoder: false
collector:
  workers: 2
  frames_per_batch: 64
  total_frames: 21824
  init_random_frames: 256
  start_method: spawn
optim:
  actor_lr: 0.0003
  value_lr: 0.0003
  alpha_lr: 0.001
  grad_clip_norm:
    actor: 10.0
    value: 10.0
    alpha: 10.0
  batch_size: 64
  updates_per_batch: 8
  replay_capacity: 50000
  eval_every_batches: 20
  eval_episodes: 4
  eval_max_decision_steps: 32
  checkpoint_every_batches: 20
  keep_checkpoints: 2
logger:
  tensorboard: auto
  progress_bar: false
experiment_name: rasls
seed: 0
device: cpu
out_root: runs
threads: 1
resume: null
