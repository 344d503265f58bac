# @package env.chain
# The reach slots: the 12 nearest neighbours of the robot's node and 8 far targets (useful
# nodes beyond the nearest ring that a path of edges reaches, the most frontier cells seen per
# metre of graph path and the most frontier cells in turn, at least 1.5 m apart), so that one
# decision can drive well past the nearest ring when that pays; without the visited-slot mask
# of the default (configs/chain/reach_unvisited.yaml), the design of the first reach-slot
# policies. rasls.config.ChainConfig.
lattice_rows: 30
lattice_cols: 30
neighbours: 20
far_slots: 8
far_separation_m: 1.5
far_order: mixed
path_feature: false
mask_visited_slots: false
