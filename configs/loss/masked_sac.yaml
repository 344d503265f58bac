# rasls.losses.MaskedDiscreteSACLoss: twin Q, target networks, automatic temperature.
gamma: 0.99
target_update_tau: 0.005
target_entropy: auto          # per sample from its valid-action count, or a number
target_entropy_weight: 0.5
alpha_init: 0.2
