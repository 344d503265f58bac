# The environment each collector worker builds with rasls.make_env.
train_scenes: procedural   # a new generated office every episode; or train, val, test, maps, a file or folder
eval_scenes: val
# What `procedural` draws (rasls.scene.procedural.ProceduralConfig): layout names (python -m
# rasls.scenes styles), outer sides in metres (6 up to mapping.map_size_m), furniture density in [0, 1].
procedural:
  layouts: [grid, l_corridor, open_plan, hallway, ring, l_u_floor, crowded]
  size_m: [6.0, 16.0]
  density: [0.2, 0.9]
# Nested rasls.config.WorldConfig overrides (robot, lidar, camera, detector, mapping, ...).
world:
  slam:
    backend: pose_graph     # noisy odometry, scan matching, gtsam pose graph (oracle: true poses)
  episode:
    max_decision_steps: 64
    episodes_per_scene: 5
# rasls.env.chain.ChainConfig fields: the semantic code and the reward terms (the graph and its
# decision slots come from the chain group: configs/chain/, `chain=reach_unvisited` (the
# default), `chain=reach`, `chain=reach_path` or `chain=paper`).
chain:
  semantics: true
  map_reward_scale: 1.0
  map_reward_threshold: 0.18
  layout_alpha: 1.0
  layout_depth: 3
  # The travel term: travel_scale per metre of what travel_reading reads, step (this decision's
  # drive, each metre paid once) or episode (the path so far at every decision: the paper's).
  travel_scale: 0.3
  travel_reading: step
  collision_penalty: -20.0
  frontier_reward_scale: 0.0
  finish_bonus: 0.0   # reward on the decision that completes the exploration (0: no term)
