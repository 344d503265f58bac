# Optimisers, replay and the update schedule.
actor_lr: 3.0e-4
value_lr: 3.0e-4
alpha_lr: 1.0e-3              # the temperature adapts within a few hundred updates
grad_clip_norm:               # largest gradient L2 norm, each network on its own; 0 or null: none
  actor: 10.0
  value: 10.0
  alpha: 10.0
batch_size: 64                # per-sample update cost is lowest from 64 up (rasls.bench)
updates_per_batch: 8          # per 64-frame batch: each transition sampled ~8 times
replay_capacity: 20000        # transitions (graph observations only, no raw maps; ~43 KB each)
eval_every_batches: 8         # greedy evaluation on eval_scenes; 0 disables it
eval_episodes: 4               # episode e on evaluation scene e % scenes (4 validation offices)
eval_max_decision_steps: 32
checkpoint_every_batches: 8
keep_checkpoints: 2
