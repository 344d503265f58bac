format: rasls-scene/1
name: office_train_03
bounds: [[0.0, 0.0], [8.5, 9.5]]
walls:
  - {start: [0.0, 0.0], end: [8.5, 0.0], thickness: 0.15}
  - {start: [8.5, 0.0], end: [8.5, 9.5], thickness: 0.15}
  - {start: [8.5, 9.5], end: [0.0, 9.5], thickness: 0.15}
  - {start: [0.0, 9.5], end: [0.0, 0.0], thickness: 0.15}
  - {start: [0.0, 3.25], end: [0.35, 3.25]}
  - {start: [1.45, 3.25], end: [4.4, 3.25]}
  - {start: [4.4, 0.0], end: [4.4, 3.25]}
  - {start: [0.0, 6.3], end: [2.25, 6.3]}
  - {start: [3.35, 6.3], end: [4.4, 6.3]}
  - {start: [4.4, 3.25], end: [4.4, 4.05]}
  - {start: [4.4, 5.15], end: [4.4, 6.3]}
  - {start: [4.4, 6.3], end: [4.4, 9.5]}
  - {start: [4.4, 3.25], end: [4.9, 3.25]}
  - {start: [6.0, 3.25], end: [8.5, 3.25]}
  - {start: [4.4, 6.3], end: [6.3, 6.3]}
  - {start: [7.4, 6.3], end: [8.5, 6.3]}
objects:
  - {category: office_desk, position: [1.99, 1.97], yaw: 3.141592653589793, size: [1.49, 0.64, 0.75]}
  - {category: office_chair, position: [1.94, 1.1], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [0.52, 5.185], yaw: -1.5707963267948966, size: [0.92, 0.89, 0.75]}
  - {category: breakfast_chair, position: [0.52, 4.385], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [0.52, 6.025], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: sofa, position: [3.9, 8.445], yaw: 1.5707963267948966, size: [1.96, 0.9, 0.85]}
  - {category: coffee_table, position: [2.74, 8.445], yaw: 1.5707963267948966, size: [1.14, 0.58, 0.45]}
  - {category: office_desk, position: [6.97, 2.88], yaw: 3.141592653589793, size: [1.28, 0.64, 0.75]}
  - {category: office_chair, position: [7.08, 2.0], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [6.37, 7.98], yaw: 0.0, size: [0.94, 0.82, 0.75]}
  - {category: breakfast_chair, position: [7.22, 7.98], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [5.46, 7.98], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: obstacle, position: [4.185, 0.625], yaw: 1.5707963267948966, size: [1.1, 0.33, 1.88]}
  - {category: obstacle, position: [2.2, 4.705], yaw: 0.0, size: [0.54, 0.59, 1.7]}
  - {category: obstacle, position: [7.955, 0.28], yaw: 0.0, size: [0.94, 0.41, 1.67]}
  - {category: obstacle, position: [8.245, 5.84], yaw: 1.5707963267948966, size: [0.82, 0.36, 1.79]}
  - {category: obstacle, position: [0.245, 0.465], yaw: -1.5707963267948966, size: [0.78, 0.34, 1.76]}
  - {category: obstacle, position: [5.72, 0.305], yaw: 0.0, size: [0.94, 0.46, 1.64]}
robot:
  start: [6.575, 5.175, -2.342]
