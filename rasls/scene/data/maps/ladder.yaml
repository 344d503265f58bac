# Corridor map ladder, seed 0, drawn by rasls.scene.corridor_maps
image: ladder.png
resolution: 0.025
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.45
free_thresh: 0.40
mode: trinary
