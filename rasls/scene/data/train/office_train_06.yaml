format: rasls-scene/1
name: office_train_06
bounds: [[0.0, 0.0], [11.0, 10.0]]
walls:
  - {start: [0.0, 0.0], end: [11.0, 0.0], thickness: 0.15}
  - {start: [11.0, 0.0], end: [11.0, 10.0], thickness: 0.15}
  - {start: [11.0, 10.0], end: [0.0, 10.0], thickness: 0.15}
  - {start: [0.0, 10.0], end: [0.0, 0.0], thickness: 0.15}
  - {start: [0.0, 3.1], end: [1.0, 3.1]}
  - {start: [2.1, 3.1], end: [3.25, 3.1]}
  - {start: [3.25, 3.1], end: [4.9, 3.1]}
  - {start: [6.0, 3.1], end: [7.2, 3.1]}
  - {start: [7.2, 3.1], end: [8.15, 3.1]}
  - {start: [9.25, 3.1], end: [11.0, 3.1]}
  - {start: [0.0, 4.7], end: [0.95, 4.7]}
  - {start: [2.05, 4.7], end: [3.25, 4.7]}
  - {start: [3.25, 4.7], end: [5.6, 4.7]}
  - {start: [6.7, 4.7], end: [7.2, 4.7]}
  - {start: [7.2, 4.7], end: [8.45, 4.7]}
  - {start: [9.55, 4.7], end: [11.0, 4.7]}
  - {start: [3.25, 0.0], end: [3.25, 3.1]}
  - {start: [7.2, 0.0], end: [7.2, 1.05]}
  - {start: [7.2, 2.15], end: [7.2, 3.1]}
  - {start: [3.25, 4.7], end: [3.25, 10.0]}
  - {start: [7.2, 4.7], end: [7.2, 8.55]}
  - {start: [7.2, 9.65], end: [7.2, 10.0]}
objects:
  - {category: office_desk, position: [2.815, 0.85], yaw: 1.5707963267948966, size: [1.55, 0.77, 0.75]}
  - {category: office_chair, position: [1.86, 0.72], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [5.14, 1.51], yaw: -1.5707963267948966, size: [1.38, 0.68, 0.75]}
  - {category: office_chair, position: [5.94, 1.4], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [8.87, 1.79], yaw: 3.141592653589793, size: [1.44, 0.64, 0.75]}
  - {category: office_chair, position: [8.72, 1.04], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: sofa, position: [2.75, 8.875], yaw: 1.5707963267948966, size: [2.1, 0.9, 0.85]}
  - {category: coffee_table, position: [1.355, 8.875], yaw: 1.5707963267948966, size: [1.15, 0.51, 0.45]}
  - {category: breakfast_table, position: [4.95, 6.75], yaw: 1.5707963267948966, size: [1.09, 1.04, 0.75]}
  - {category: breakfast_chair, position: [4.95, 7.735], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [4.95, 5.845], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: sofa, position: [10.51, 8.02], yaw: 1.5707963267948966, size: [1.71, 0.83, 0.85]}
  - {category: coffee_table, position: [9.295, 8.02], yaw: 1.5707963267948966, size: [0.93, 0.58, 0.45]}
  - {category: obstacle, position: [0.24, 1.63], yaw: -1.5707963267948966, size: [1.07, 0.33, 1.42]}
  - {category: obstacle, position: [2.81, 4.98], yaw: 0.0, size: [0.78, 0.46, 1.32]}
  - {category: obstacle, position: [7.43, 6.5], yaw: -1.5707963267948966, size: [1.17, 0.36, 1.97]}
  - {category: obstacle, position: [10.73, 0.505], yaw: 1.5707963267948966, size: [0.86, 0.39, 1.83]}
robot:
  start: [6.475, 5.525, 1.031]
