format: rasls-scene/1
name: office_train_02
bounds: [[0.0, 0.0], [9.5, 10.0]]
walls:
  - {start: [0.0, 0.0], end: [9.5, 0.0], thickness: 0.15}
  - {start: [9.5, 0.0], end: [9.5, 10.0], thickness: 0.15}
  - {start: [9.5, 10.0], end: [0.0, 10.0], thickness: 0.15}
  - {start: [0.0, 10.0], end: [0.0, 0.0], thickness: 0.15}
  - {start: [0.0, 5.9], end: [1.25, 5.9]}
  - {start: [2.35, 5.9], end: [4.45, 5.9]}
  - {start: [4.45, 0.0], end: [4.45, 2.45]}
  - {start: [4.45, 3.55], end: [4.45, 5.9]}
  - {start: [4.45, 5.9], end: [4.45, 8.4]}
  - {start: [4.45, 9.5], end: [4.45, 10.0]}
  - {start: [4.45, 5.9], end: [7.4, 5.9]}
  - {start: [8.5, 5.9], end: [9.5, 5.9]}
objects:
  - {category: office_desk, position: [1.45, 2.79], yaw: -1.5707963267948966, size: [1.48, 0.62, 0.75]}
  - {category: office_chair, position: [2.09, 2.88], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [4.06, 6.715], yaw: 1.5707963267948966, size: [1.53, 0.68, 0.75]}
  - {category: office_chair, position: [3.13, 6.745], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [6.5, 3.18], yaw: 1.5707963267948966, size: [0.92, 0.9, 0.75]}
  - {category: breakfast_chair, position: [5.75, 3.18], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [7.29, 3.18], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: sofa, position: [6.345, 8.06], yaw: -1.5707963267948966, size: [1.87, 0.83, 0.85]}
  - {category: coffee_table, position: [7.58, 8.06], yaw: -1.5707963267948966, size: [0.91, 0.54, 0.45]}
  - {category: office_desk, position: [0.39, 8.13], yaw: -1.5707963267948966, size: [1.28, 0.63, 0.75]}
  - {category: office_chair, position: [1.055, 8.1], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [8.0, 1.62], yaw: 3.141592653589793, size: [0.49, 0.32, 1.99]}
  - {category: obstacle, position: [2.325, 8.71], yaw: 1.5707963267948966, size: [1.0, 0.47, 1.69]}
  - {category: obstacle, position: [0.255, 1.75], yaw: -1.5707963267948966, size: [0.82, 0.36, 1.28]}
  - {category: obstacle, position: [0.555, 0.295], yaw: 0.0, size: [0.96, 0.44, 1.92]}
robot:
  start: [3.325, 4.775, 2.749]
