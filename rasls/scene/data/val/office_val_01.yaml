format: rasls-scene/1
name: office_val_01
bounds: [[0.0, 0.0], [10.0, 8.5]]
walls:
  - {start: [0.0, 0.0], end: [10.0, 0.0], thickness: 0.15}
  - {start: [10.0, 0.0], end: [10.0, 8.5], thickness: 0.15}
  - {start: [10.0, 8.5], end: [0.0, 8.5], thickness: 0.15}
  - {start: [0.0, 8.5], end: [0.0, 0.0], thickness: 0.15}
  - {start: [3.45, 0.0], end: [3.45, 1.05]}
  - {start: [3.45, 2.15], end: [3.45, 3.7]}
  - {start: [3.45, 3.7], end: [3.45, 3.95]}
  - {start: [3.45, 5.05], end: [3.45, 5.35]}
  - {start: [3.45, 5.35], end: [5.05, 5.35]}
  - {start: [5.05, 0.0], end: [5.05, 3.75]}
  - {start: [5.05, 5.35], end: [5.3, 5.35]}
  - {start: [6.4, 5.35], end: [6.7, 5.35]}
  - {start: [6.7, 5.35], end: [7.15, 5.35]}
  - {start: [8.25, 5.35], end: [10.0, 5.35]}
  - {start: [5.05, 3.75], end: [5.6, 3.75]}
  - {start: [6.7, 3.75], end: [10.0, 3.75]}
  - {start: [0.0, 3.7], end: [3.45, 3.7]}
  - {start: [3.45, 5.35], end: [3.45, 8.5]}
  - {start: [6.7, 5.35], end: [6.7, 8.5]}
objects:
  - {category: obstacle, position: [4.785, 1.19], yaw: 1.5707963267948966, size: [0.58, 0.43, 1.61]}
  - {category: obstacle, position: [9.655, 4.155], yaw: 1.5707963267948966, size: [0.71, 0.54, 1.75]}
  - {category: sofa, position: [0.995, 3.22], yaw: 3.141592653589793, size: [1.84, 0.86, 0.85]}
  - {category: coffee_table, position: [0.995, 2.08], yaw: 3.141592653589793, size: [0.93, 0.54, 0.45]}
  - {category: sofa, position: [2.975, 6.45], yaw: 1.5707963267948966, size: [1.93, 0.85, 0.85]}
  - {category: coffee_table, position: [1.535, 6.45], yaw: 1.5707963267948966, size: [1.18, 0.57, 0.45]}
  - {category: breakfast_table, position: [6.225, 7.365], yaw: 1.5707963267948966, size: [0.93, 0.85, 0.75]}
  - {category: breakfast_chair, position: [6.225, 8.2], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [6.225, 6.52], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [5.36, 7.365], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [8.28, 6.65], yaw: 0.0, size: [1.37, 0.76, 0.75]}
  - {category: office_chair, position: [8.35, 7.36], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [7.93, 1.79], yaw: -1.5707963267948966, size: [1.37, 0.66, 0.75]}
  - {category: office_chair, position: [8.81, 1.91], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [7.27, 1.79], yaw: 1.5707963267948966, size: [1.37, 0.66, 0.75]}
  - {category: office_chair, position: [6.59, 1.93], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [0.665, 0.335], yaw: 0.0, size: [1.18, 0.52, 1.22]}
  - {category: obstacle, position: [0.3, 5.08], yaw: -1.5707963267948966, size: [0.55, 0.45, 1.3]}
  - {category: obstacle, position: [3.17, 0.38], yaw: 1.5707963267948966, size: [0.61, 0.46, 1.49]}
  - {category: obstacle, position: [0.265, 7.96], yaw: -1.5707963267948966, size: [0.93, 0.38, 1.73]}
robot:
  start: [1.375, 7.825, -1.337]
