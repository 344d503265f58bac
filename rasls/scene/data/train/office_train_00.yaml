format: rasls-scene/1
name: office_train_00
bounds: [[0.0, 0.0], [12.0, 9.5]]
walls:
  - {start: [0.0, 0.0], end: [12.0, 0.0], thickness: 0.15}
  - {start: [12.0, 0.0], end: [12.0, 9.5], thickness: 0.15}
  - {start: [12.0, 9.5], end: [0.0, 9.5], thickness: 0.15}
  - {start: [0.0, 9.5], end: [0.0, 0.0], thickness: 0.15}
  - {start: [0.0, 3.2], end: [1.45, 3.2]}
  - {start: [2.55, 3.2], end: [6.8, 3.2]}
  - {start: [6.8, 3.2], end: [9.95, 3.2]}
  - {start: [11.05, 3.2], end: [12.0, 3.2]}
  - {start: [0.0, 4.8], end: [5.05, 4.8]}
  - {start: [6.15, 4.8], end: [6.8, 4.8]}
  - {start: [6.8, 4.8], end: [8.0, 4.8]}
  - {start: [9.1, 4.8], end: [12.0, 4.8]}
  - {start: [6.8, 0.0], end: [6.8, 3.2]}
  - {start: [6.8, 4.8], end: [6.8, 9.5]}
objects:
  - {category: office_desk, position: [0.45, 0.685], yaw: -1.5707963267948966, size: [1.22, 0.75, 0.75]}
  - {category: office_chair, position: [1.305, 0.825], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [7.2, 2.08], yaw: -1.5707963267948966, size: [0.85, 0.7, 0.75]}
  - {category: breakfast_chair, position: [7.2, 1.275], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [7.2, 2.925], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [7.93, 2.08], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [6.445, 7.9], yaw: 1.5707963267948966, size: [1.56, 0.61, 0.75]}
  - {category: office_chair, position: [5.59, 7.87], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: sofa, position: [11.02, 8.975], yaw: 3.141592653589793, size: [1.81, 0.9, 0.85]}
  - {category: coffee_table, position: [11.02, 7.515], yaw: 3.141592653589793, size: [0.99, 0.52, 0.45]}
  - {category: office_desk, position: [5.3, 0.425], yaw: 0.0, size: [1.5, 0.7, 0.75]}
  - {category: office_chair, position: [5.17, 1.355], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [11.755, 2.61], yaw: 1.5707963267948966, size: [1.08, 0.34, 1.53]}
  - {category: office_desk, position: [2.2, 6.94], yaw: 1.5707963267948966, size: [1.35, 0.62, 0.75]}
  - {category: office_chair, position: [1.39, 6.87], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [8.22, 7.7], yaw: 3.141592653589793, size: [1.14, 0.52, 1.89]}
  - {category: obstacle, position: [3.82, 2.855], yaw: 3.141592653589793, size: [0.74, 0.59, 1.65]}
  - {category: office_desk, position: [3.87, 5.235], yaw: 0.0, size: [1.25, 0.77, 0.75]}
  - {category: office_chair, position: [3.83, 5.94], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [0.37, 2.865], yaw: 3.141592653589793, size: [0.59, 0.57, 1.38]}
robot:
  start: [8.725, 8.825, 2.907]
