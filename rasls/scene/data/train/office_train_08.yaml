format: rasls-scene/1
name: office_train_08
bounds: [[0.0, 0.0], [10.0, 14.0]]
walls:
  - {start: [0.0, 0.0], end: [10.0, 0.0], thickness: 0.15}
  - {start: [10.0, 0.0], end: [10.0, 14.0], thickness: 0.15}
  - {start: [10.0, 14.0], end: [0.0, 14.0], thickness: 0.15}
  - {start: [0.0, 14.0], end: [0.0, 0.0], thickness: 0.15}
  - {start: [3.45, 0.0], end: [3.45, 1.35]}
  - {start: [3.45, 2.45], end: [3.45, 3.1]}
  - {start: [3.45, 3.1], end: [3.45, 4.8]}
  - {start: [3.45, 5.9], end: [3.45, 6.4]}
  - {start: [3.45, 6.4], end: [3.45, 6.75]}
  - {start: [3.45, 7.85], end: [3.45, 10.25]}
  - {start: [3.45, 10.25], end: [3.45, 12.55]}
  - {start: [3.45, 13.65], end: [3.45, 14.0]}
  - {start: [5.05, 0.0], end: [5.05, 1.35]}
  - {start: [5.05, 2.45], end: [5.05, 3.1]}
  - {start: [5.05, 3.1], end: [5.05, 5.05]}
  - {start: [5.05, 6.15], end: [5.05, 6.4]}
  - {start: [5.05, 6.4], end: [5.05, 6.9]}
  - {start: [5.05, 8.0], end: [5.05, 10.25]}
  - {start: [5.05, 10.25], end: [5.05, 11.3]}
  - {start: [5.05, 12.4], end: [5.05, 14.0]}
  - {start: [0.0, 3.1], end: [1.2, 3.1]}
  - {start: [2.3, 3.1], end: [3.45, 3.1]}
  - {start: [0.0, 6.4], end: [3.45, 6.4]}
  - {start: [0.0, 10.25], end: [1.65, 10.25]}
  - {start: [2.75, 10.25], end: [3.45, 10.25]}
  - {start: [5.05, 3.1], end: [10.0, 3.1]}
  - {start: [5.05, 6.4], end: [6.35, 6.4]}
  - {start: [7.45, 6.4], end: [10.0, 6.4]}
  - {start: [5.05, 10.25], end: [10.0, 10.25]}
objects:
  - {category: obstacle, position: [3.72, 11.82], yaw: -1.5707963267948966, size: [0.89, 0.44, 1.31]}
  - {category: office_desk, position: [0.725, 0.38], yaw: 0.0, size: [1.3, 0.61, 0.75]}
  - {category: office_chair, position: [0.695, 1.095], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [1.065, 5.985], yaw: 3.141592653589793, size: [0.87, 0.73, 0.75]}
  - {category: breakfast_chair, position: [0.3, 5.985], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.87, 5.985], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.065, 5.17], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [1.2, 8.27], yaw: -1.5707963267948966, size: [1.56, 0.64, 0.75]}
  - {category: office_chair, position: [1.95, 8.23], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [0.525, 12.79], yaw: -1.5707963267948966, size: [0.98, 0.9, 0.75]}
  - {category: breakfast_chair, position: [0.525, 11.99], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [0.525, 13.7], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [9.56, 0.875], yaw: 1.5707963267948966, size: [1.6, 0.73, 0.75]}
  - {category: office_chair, position: [8.865, 0.895], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: sofa, position: [9.49, 4.155], yaw: 1.5707963267948966, size: [2.01, 0.87, 0.85]}
  - {category: coffee_table, position: [8.2, 4.155], yaw: 1.5707963267948966, size: [1.18, 0.57, 0.45]}
  - {category: office_desk, position: [7.625, 8.71], yaw: 1.5707963267948966, size: [1.23, 0.61, 0.75]}
  - {category: office_chair, position: [6.96, 8.84], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [7.73, 12.1], yaw: 3.141592653589793, size: [0.93, 0.82, 0.75]}
  - {category: breakfast_chair, position: [6.945, 12.1], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [8.615, 12.1], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [7.73, 11.32], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [7.73, 12.84], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: obstacle, position: [0.39, 2.765], yaw: 3.141592653589793, size: [0.63, 0.57, 1.68]}
  - {category: obstacle, position: [3.105, 3.665], yaw: 1.5707963267948966, size: [1.03, 0.59, 1.69]}
  - {category: office_desk, position: [7.05, 1.97], yaw: 3.141592653589793, size: [1.53, 0.74, 0.75]}
  - {category: office_chair, position: [7.02, 1.06], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [5.355, 13.45], yaw: -1.5707963267948966, size: [0.95, 0.51, 1.28]}
  - {category: obstacle, position: [3.22, 0.49], yaw: 1.5707963267948966, size: [0.83, 0.36, 1.32]}
  - {category: obstacle, position: [8.87, 7.74], yaw: 1.5707963267948966, size: [0.67, 0.38, 1.72]}
  - {category: obstacle, position: [9.755, 10.81], yaw: 1.5707963267948966, size: [1.02, 0.34, 1.36]}
  - {category: obstacle, position: [5.33, 0.29], yaw: 0.0, size: [0.46, 0.43, 1.22]}
robot:
  start: [4.475, 6.525, -1.285]
