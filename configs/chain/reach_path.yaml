# @package env.chain
# The reach slots (configs/chain/reach.yaml) and one more node feature: each node's shortest
# path along the graph's edges from the robot's node, per 10 m, so that the policy sees what a
# far target costs to reach (behind a wall it costs more than its straight-line distance says).
lattice_rows: 30
lattice_cols: 30
neighbours: 20
far_slots: 8
far_separation_m: 1.5
far_order: mixed
path_feature: true
path_scale_m: 10.0
mask_visited_slots: false
