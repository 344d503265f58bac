# @package env.chain
# The paper's graph: 900 candidates, each decision one of the 20 nearest neighbours of the
# robot's node (the paper-faithful ablation of the default `reach` slots).
lattice_rows: 30
lattice_cols: 30
neighbours: 20
far_slots: 0
path_feature: false
mask_visited_slots: false
