format: rasls-scene/1
name: office_train_11
bounds: [[0.0, 0.0], [9.0, 11.0]]
walls:
  - {start: [0.0, 0.0], end: [9.0, 0.0], thickness: 0.15}
  - {start: [9.0, 0.0], end: [9.0, 11.0], thickness: 0.15}
  - {start: [9.0, 11.0], end: [0.0, 11.0], thickness: 0.15}
  - {start: [0.0, 11.0], end: [0.0, 0.0], thickness: 0.15}
  - {start: [0.0, 3.45], end: [3.05, 3.45]}
  - {start: [4.15, 3.45], end: [4.8, 3.45]}
  - {start: [4.8, 0.0], end: [4.8, 3.45]}
  - {start: [0.0, 7.2], end: [0.65, 7.2]}
  - {start: [1.75, 7.2], end: [4.8, 7.2]}
  - {start: [4.8, 3.45], end: [4.8, 4.7]}
  - {start: [4.8, 5.8], end: [4.8, 7.2]}
  - {start: [4.8, 7.2], end: [4.8, 8.05]}
  - {start: [4.8, 9.15], end: [4.8, 11.0]}
  - {start: [4.8, 3.45], end: [5.25, 3.45]}
  - {start: [6.35, 3.45], end: [9.0, 3.45]}
  - {start: [4.8, 7.2], end: [9.0, 7.2]}
objects:
  - {category: breakfast_table, position: [2.26, 1.425], yaw: 0.0, size: [0.94, 0.71, 0.75]}
  - {category: breakfast_chair, position: [3.18, 1.425], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.42, 1.425], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [2.26, 2.18], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [2.07, 5.42], yaw: 1.5707963267948966, size: [1.33, 0.62, 0.75]}
  - {category: office_chair, position: [1.41, 5.28], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [2.69, 5.42], yaw: -1.5707963267948966, size: [1.33, 0.62, 0.75]}
  - {category: office_chair, position: [3.55, 5.41], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [2.83, 7.58], yaw: 0.0, size: [1.29, 0.66, 0.75]}
  - {category: office_chair, position: [2.97, 8.29], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: sofa, position: [7.915, 0.515], yaw: 0.0, size: [2.02, 0.88, 0.85]}
  - {category: coffee_table, position: [7.915, 1.86], yaw: 0.0, size: [1.18, 0.51, 0.45]}
  - {category: sofa, position: [7.09, 6.705], yaw: 3.141592653589793, size: [1.64, 0.89, 0.85]}
  - {category: coffee_table, position: [7.09, 5.4], yaw: 3.141592653589793, size: [1.09, 0.52, 0.45]}
  - {category: office_desk, position: [8.585, 9.26], yaw: 1.5707963267948966, size: [1.33, 0.68, 0.75]}
  - {category: office_chair, position: [7.675, 9.14], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [4.065, 10.595], yaw: 3.141592653589793, size: [1.37, 0.66, 0.75]}
  - {category: office_chair, position: [4.205, 9.745], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [7.14, 3.195], yaw: 3.141592653589793, size: [0.43, 0.41, 1.33]}
  - {category: obstacle, position: [8.69, 3.745], yaw: 1.5707963267948966, size: [0.49, 0.47, 1.71]}
  - {category: obstacle, position: [6.005, 2.04], yaw: -1.5707963267948966, size: [0.52, 0.37, 1.49]}
  - {category: obstacle, position: [5.055, 6.695], yaw: -1.5707963267948966, size: [0.91, 0.41, 1.3]}
  - {category: obstacle, position: [6.23, 10.655], yaw: 3.141592653589793, size: [0.61, 0.54, 1.4]}
  - {category: obstacle, position: [1.82, 3.725], yaw: 0.0, size: [0.98, 0.45, 1.88]}
robot:
  start: [0.875, 9.775, 2.23]
