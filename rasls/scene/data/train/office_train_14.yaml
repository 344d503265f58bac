format: rasls-scene/1
name: office_train_14
bounds: [[0.0, 0.0], [13.0, 10.0]]
walls:
  - {start: [0.0, 0.0], end: [13.0, 0.0], thickness: 0.15}
  - {start: [13.0, 0.0], end: [13.0, 10.0], thickness: 0.15}
  - {start: [13.0, 10.0], end: [0.0, 10.0], thickness: 0.15}
  - {start: [0.0, 10.0], end: [0.0, 0.0], thickness: 0.15}
  - {start: [3.95, 0.0], end: [3.95, 0.65]}
  - {start: [3.95, 1.75], end: [3.95, 3.6]}
  - {start: [0.0, 3.6], end: [0.7, 3.6]}
  - {start: [1.8, 3.6], end: [3.95, 3.6]}
  - {start: [8.1, 0.0], end: [8.1, 3.6]}
  - {start: [3.95, 3.6], end: [4.65, 3.6]}
  - {start: [5.75, 3.6], end: [8.1, 3.6]}
  - {start: [8.1, 3.6], end: [11.05, 3.6]}
  - {start: [12.15, 3.6], end: [13.0, 3.6]}
  - {start: [3.95, 3.6], end: [3.95, 6.8]}
  - {start: [0.0, 6.8], end: [1.8, 6.8]}
  - {start: [2.9, 6.8], end: [3.95, 6.8]}
  - {start: [8.1, 3.6], end: [8.1, 4.3]}
  - {start: [8.1, 5.4], end: [8.1, 6.8]}
  - {start: [3.95, 6.8], end: [8.1, 6.8]}
  - {start: [8.1, 6.8], end: [10.5, 6.8]}
  - {start: [11.6, 6.8], end: [13.0, 6.8]}
  - {start: [8.1, 6.8], end: [8.1, 8.15]}
  - {start: [8.1, 9.25], end: [8.1, 10.0]}
objects:
  - {category: office_desk, position: [2.3, 0.42], yaw: 0.0, size: [1.33, 0.69, 0.75]}
  - {category: office_chair, position: [2.45, 1.235], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [6.845, 0.54], yaw: 0.0, size: [1.16, 0.93, 0.75]}
  - {category: breakfast_chair, position: [7.825, 0.54], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [5.945, 0.54], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_table, position: [10.92, 1.225], yaw: 3.141592653589793, size: [0.96, 0.89, 0.75]}
  - {category: breakfast_chair, position: [10.02, 1.225], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [11.77, 1.225], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_table, position: [1.99, 5.145], yaw: 3.141592653589793, size: [1.2, 1.09, 0.75]}
  - {category: breakfast_chair, position: [1.01, 5.145], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [2.95, 5.145], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: sofa, position: [4.42, 5.89], yaw: -1.5707963267948966, size: [1.72, 0.84, 0.85]}
  - {category: coffee_table, position: [5.875, 5.89], yaw: -1.5707963267948966, size: [1.07, 0.51, 0.45]}
  - {category: sofa, position: [9.96, 4.055], yaw: 0.0, size: [1.87, 0.81, 0.85]}
  - {category: coffee_table, position: [9.96, 5.245], yaw: 0.0, size: [1.13, 0.53, 0.45]}
  - {category: office_desk, position: [0.4, 9.14], yaw: -1.5707963267948966, size: [1.57, 0.65, 0.75]}
  - {category: office_chair, position: [1.255, 9.12], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [5.54, 9.57], yaw: 3.141592653589793, size: [1.55, 0.71, 0.75]}
  - {category: office_chair, position: [5.51, 8.815], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [12.605, 9.245], yaw: 1.5707963267948966, size: [1.36, 0.64, 0.75]}
  - {category: office_chair, position: [11.835, 9.135], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [12.715, 3.345], yaw: 3.141592653589793, size: [0.42, 0.41, 1.83]}
  - {category: obstacle, position: [12.75, 6.185], yaw: 1.5707963267948966, size: [1.13, 0.35, 1.26]}
  - {category: obstacle, position: [0.45, 7.055], yaw: 0.0, size: [0.75, 0.41, 1.44]}
  - {category: office_desk, position: [9.89, 9.56], yaw: 3.141592653589793, size: [1.33, 0.73, 0.75]}
  - {category: office_chair, position: [9.92, 8.665], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [8.325, 2.37], yaw: -1.5707963267948966, size: [0.63, 0.35, 1.71]}
  - {category: obstacle, position: [8.56, 6.545], yaw: 3.141592653589793, size: [0.82, 0.41, 1.61]}
robot:
  start: [11.775, 7.875, -2.409]
