# torchrl MultiSyncCollector over worker processes, each with its own environment.
workers: 2
frames_per_batch: 64          # decision steps per collected batch, all workers together
total_frames: 2048
init_random_frames: 256       # random valid actions before the policy acts
start_method: spawn           # "fork" starts faster where the platform allows it
