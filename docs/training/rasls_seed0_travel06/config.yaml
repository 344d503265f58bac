experiment_name: rasls
seed: 0
device: cpu
out_root: runs/probe_travel06
resume: null
threads: 1
env:
  train_scenes: procedural
  eval_scenes: val
  world:
    robot:
      radius_m: 0.22
      body_height_m: 0.18
      max_linear_speed_mps: 0.26
      max_angular_speed_radps: 1.82
      control_period_s: 0.1
    lidar:
      num_beams: 360
      max_range_m: 3.5
      min_range_m: 0.12
      mount_height_m: 0.2
      range_noise_std_m: 0.01
      range_noise_fraction: 0.01
      dropout_rate: 0.01
      grazing_dropout_start_deg: 70.0
      grazing_dropout_rate: 0.5
      dropout_reading: invalid
      rate_hz: 5.0
    camera:
      width_px: 64
      height_px: 48
      horizontal_fov_deg: 60.0
      near_m: 0.1
      far_m: 5.0
      mount_height_m: 0.3
      rate_hz: 2.0
    detector:
      min_pixels: 12
      max_depth_m: 4.0
      miss_rate: 0.15
      far_miss_rate: 0.4
      miss_rise_start_m: 1.5
      occlusion_full_visibility: 0.65
      occlusion_min_visibility: 0.2
      false_detection_rate: 0.05
      box_jitter_px: 1.0
      depth_jitter_m: 0.01
      depth_jitter_per_m2: 0.005
      silhouette_near_m: 0.1
      confidence: 0.9
      false_detection_min_confidence: 0.3
      footprint_points: 256
      class_depth_prior_m:
      - 0.7
      - 0.5
      - 0.9
      - 0.45
      - 0.85
      - 0.55
    mapping:
      resolution_m: 0.05
      log_odds_hit: 0.85
      log_odds_miss: -0.4
      log_odds_min: -2.0
      log_odds_max: 3.5
      free_threshold: -0.3
      occupied_threshold: 0.6
      hit_offset_m: 0.0
      scan_update: per_cell
      semantic_min_observations: 2
      map_size_m:
      - 16.0
      - 16.0
    navigation:
      inflation_margin_m: 0.05
      unknown_is_free: false
      unknown_gap_cells: 1
      goal_tolerance_m: 0.15
      lookahead_m: 0.4
      heading_tolerance_rad: 0.6
      replan_period_s: 1.0
      timeout_s: 120.0
      goal_snap_radius_m: 0.5
      start_snap_radius_m: 0.3
      recovery_inflation_margin_m: 0.0
      clearance_weight: 2.0
      clearance_falloff_m: 0.3
      shortcut_slack_cells: 1.0
      shortcut_keeps_clearance: true
      slowdown_distance_m: 0.5
      turn_gain_per_s: 2.0
      turn_resume_fraction: 0.5
      max_corner_cut_m: 0.05
      obstacle_layer_scans: 0
    episode:
      max_decision_steps: 32
      success_coverage: 0.95
      crash_after_failures: 2
      episodes_per_scene: 5
      path_points: 32
    odometry:
      rot_var_per_rad: 0.0005
      rot_var_per_m: 0.0002
      trans_var_per_m: 0.001
      trans_var_per_rad: 0.0001
    slam:
      backend: pose_graph
      keyframe_distance_m: 0.2
      keyframe_angle_rad: 0.3
      match_resolution_m: 0.025
      match_sigma_m: 0.05
      match_window_xy_m: 0.05
      match_window_yaw_rad: 0.08
      match_step_xy_m: 0.05
      match_step_yaw_rad: 0.02
      match_refine_levels: 5
      match_coarse_points: 120
      match_prior_weight: 0.003
      match_prior_sigma_xy_m: 0.015
      match_prior_sigma_yaw_rad: 0.01
      match_max_gap_m: 0.2
      match_polyline_spacing_m: 0.025
      match_polyline_smoothing: 2
      match_polyline_bridge_beams: 2
      match_inlier_distance_m: 0.075
      match_range_noise_std_m: 0.01
      match_range_noise_fraction: 0.0
      match_map_reach: true
      match_map_reach_margin_m: 0.2
      match_min_points: 40
      min_match_quality: 0.5
      keyframe_matching: true
      local_map_keyframes: 30
      local_map_reuse_keyframes: 3
      local_map_reuse_distance_m: 0.05
      local_map_reuse_margin_m: 0.2
      loop_closure: true
      loop_radius_m: 1.5
      loop_min_keyframe_gap: 20
      loop_interval_keyframes: 5
      loop_submap_keyframes: 2
      loop_submap_radius_m: 1.0
      loop_submap_max_keyframes: 8
      loop_candidates: 2
      loop_window_xy_m: 0.3
      loop_window_yaw_rad: 0.2
      loop_step_xy_m: 0.05
      loop_step_yaw_rad: 0.02
      loop_min_quality: 0.85
      loop_max_correction_m: 0.05
      loop_max_correction_per_m: 0.02
      prior_sigma_xy_m: 0.001
      prior_sigma_yaw_rad: 0.001
      match_sigma_xy_m: 0.02
      match_sigma_yaw_rad: 0.01
      odometry_sigma_xy_m: 0.05
      odometry_sigma_yaw_rad: 0.05
      loop_sigma_xy_m: 0.04
      loop_sigma_yaw_rad: 0.02
      loop_robust_kernel: huber
      loop_robust_k: 1.345
      match_covariance: false
      match_covariance_step_m: 0.05
      match_covariance_max_ratio: 10.0
      loop_extra_iterations: 3
      relinearize_threshold: 0.01
      redraw_tolerance_m: 0.02
      redraw_tolerance_rad: 0.006
      manhattan_heading: true
      manhattan_sigma_yaw_rad: 0.003
      manhattan_window_rad: 0.035
      manhattan_step_rad: 0.0035
      manhattan_min_contrast: 1.5
      manhattan_bin_m: 0.01
      manhattan_blur_m: 0.01
  chain:
    lattice_rows: 30
    lattice_cols: 30
    neighbours: 20
    far_slots: 8
    far_separation_m: 1.5
    far_order: mixed
    path_feature: true
    path_scale_m: 10.0
    mask_visited_slots: true
    budget_feature: true
    utility_scale: 100.0
    visited_radius_m: 0.5
    semantics: true
    semantic_normalization: log
    map_reward_scale: 1.0
    map_reward_threshold: 0.18
    map_reward_open_kernel: 3
    layout_alpha: 1.0
    layout_depth: 3
    travel_scale: 0.6
    travel_reading: step
    time_scale: 0.0
    collision_penalty: -20.0
    frontier_reward_scale: 0.0
    finish_bonus: 20.0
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
model:
  preset: cpu
loss:
  gamma: 0.99
  gamma_per_second: null
  target_update_tau: 0.005
  target_entropy: auto
  target_entropy_weight: 0.5
  alpha_init: 0.2
  target_encoder: false
collector:
  workers: 2
  frames_per_batch: 64
  total_frames: 12800
  init_random_frames: 256
  start_method: spawn
  backend: local
  ray:
    address: ''
    num_cpus_per_collector: 1.0
    memory_mb_per_collector: 2048
    connect_timeout_s: 20.0
    max_restarts: 2
    runtime_env:
      working_dir: ''
      py_modules: []
      excludes: []
      pip: []
      env_vars: {}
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
