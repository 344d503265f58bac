# rasls.losses.SharedTrunkSACLoss: one shared graph encoder, twin Q heads with moving-average
# targets, the pointer actor, automatic temperature; masked over the valid neighbour slots.
gamma: 0.99                   # discount per decision (the paper's)
gamma_per_second: null        # a number in (0, 1): discount per simulated second of the drive instead
target_update_tau: 0.005
target_entropy: auto          # per sample from its valid-action count, or a number
target_entropy_weight: 0.5
alpha_init: 0.2
target_encoder: false         # true: the target Q heads get a moving-average encoder (SAC-AE)
