# @package env.chain
# The default decision slots: the reach slots (configs/chain/reach.yaml) with the slots of
# visited nodes invalid while a slot of an unvisited node is valid. A visited node sees no
# frontier, so a decision that targets one reveals nothing where it ends, and without the mask
# a policy can spend its decisions between two visited nodes near the start.
# rasls.config.ChainConfig.
lattice_rows: 30
lattice_cols: 30
neighbours: 20
far_slots: 8
far_separation_m: 1.5
far_order: mixed
path_feature: false
mask_visited_slots: true
