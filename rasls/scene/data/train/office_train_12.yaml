format: rasls-scene/1
name: office_train_12
bounds: [[0.0, 0.0], [9.5, 13.5]]
walls:
  - {start: [0.0, 0.0], end: [9.5, 0.0], thickness: 0.15}
  - {start: [9.5, 0.0], end: [9.5, 13.5], thickness: 0.15}
  - {start: [9.5, 13.5], end: [0.0, 13.5], thickness: 0.15}
  - {start: [0.0, 13.5], end: [0.0, 0.0], thickness: 0.15}
  - {start: [3.0, 0.0], end: [3.0, 1.1]}
  - {start: [3.0, 2.2], end: [3.0, 5.5]}
  - {start: [3.0, 5.5], end: [3.0, 7.55]}
  - {start: [3.0, 8.65], end: [3.0, 9.35]}
  - {start: [3.0, 9.35], end: [3.0, 11.3]}
  - {start: [3.0, 12.4], end: [3.0, 13.5]}
  - {start: [4.6, 0.0], end: [4.6, 3.3]}
  - {start: [4.6, 4.4], end: [4.6, 5.5]}
  - {start: [4.6, 5.5], end: [4.6, 6.2]}
  - {start: [4.6, 7.3], end: [4.6, 9.35]}
  - {start: [4.6, 9.35], end: [4.6, 9.95]}
  - {start: [4.6, 11.05], end: [4.6, 13.5]}
  - {start: [0.0, 5.5], end: [3.0, 5.5]}
  - {start: [0.0, 9.35], end: [3.0, 9.35]}
  - {start: [4.6, 5.5], end: [9.5, 5.5]}
  - {start: [4.6, 9.35], end: [9.5, 9.35]}
objects:
  - {category: obstacle, position: [3.225, 9.18], yaw: -1.5707963267948966, size: [0.66, 0.35, 1.82]}
  - {category: office_desk, position: [0.86, 5.075], yaw: 3.141592653589793, size: [1.57, 0.75, 0.75]}
  - {category: office_chair, position: [0.8, 4.22], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [1.355, 7.48], yaw: 1.5707963267948966, size: [1.07, 0.97, 0.75]}
  - {category: breakfast_chair, position: [1.355, 8.355], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.355, 6.505], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_table, position: [1.045, 13.09], yaw: 3.141592653589793, size: [0.83, 0.67, 0.75]}
  - {category: breakfast_chair, position: [0.3, 13.09], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.77, 13.09], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.045, 12.355], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [7.85, 3.27], yaw: -1.5707963267948966, size: [1.26, 0.64, 0.75]}
  - {category: office_chair, position: [8.47, 3.4], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [7.21, 3.27], yaw: 1.5707963267948966, size: [1.26, 0.64, 0.75]}
  - {category: office_chair, position: [6.36, 3.15], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: sofa, position: [8.35, 5.985], yaw: 0.0, size: [2.15, 0.87, 0.85]}
  - {category: coffee_table, position: [8.35, 7.4], yaw: 0.0, size: [1.02, 0.5, 0.45]}
  - {category: office_desk, position: [7.545, 11.83], yaw: -1.5707963267948966, size: [1.55, 0.69, 0.75]}
  - {category: office_chair, position: [8.42, 11.85], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [6.855, 11.83], yaw: 1.5707963267948966, size: [1.55, 0.69, 0.75]}
  - {category: office_chair, position: [6.09, 11.71], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [0.855, 0.405], yaw: 0.0, size: [1.56, 0.66, 0.75]}
  - {category: office_chair, position: [0.985, 1.105], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [1.57, 10.99], yaw: 3.141592653589793, size: [0.52, 0.46, 1.3]}
  - {category: office_desk, position: [7.09, 0.445], yaw: 0.0, size: [1.22, 0.74, 0.75]}
  - {category: office_chair, position: [7.14, 1.345], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [9.195, 9.03], yaw: 3.141592653589793, size: [0.46, 0.54, 1.38]}
  - {category: obstacle, position: [1.54, 9.685], yaw: 0.0, size: [0.96, 0.57, 1.57]}
  - {category: obstacle, position: [6.19, 5.74], yaw: 0.0, size: [0.73, 0.38, 1.42]}
  - {category: obstacle, position: [6.78, 9.675], yaw: 0.0, size: [0.72, 0.55, 1.23]}
robot:
  start: [6.875, 4.525, -2.026]
