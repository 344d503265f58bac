format: rasls-scene/1
name: office_val_00
bounds: [[0.0, 0.0], [10.0, 10.0]]
walls:
  - {start: [0.0, 0.0], end: [10.0, 0.0], thickness: 0.15}
  - {start: [10.0, 0.0], end: [10.0, 10.0], thickness: 0.15}
  - {start: [10.0, 10.0], end: [0.0, 10.0], thickness: 0.15}
  - {start: [0.0, 10.0], end: [0.0, 0.0], thickness: 0.15}
  - {start: [5.85, 6.85], end: [5.85, 7.35]}
  - {start: [5.85, 8.45], end: [5.85, 10.0]}
  - {start: [5.85, 4.9], end: [5.85, 5.15]}
  - {start: [5.85, 6.25], end: [5.85, 6.85]}
  - {start: [4.25, 4.9], end: [5.85, 4.9]}
  - {start: [4.25, 6.5], end: [4.25, 10.0]}
  - {start: [0.0, 4.9], end: [1.1, 4.9]}
  - {start: [2.2, 4.9], end: [4.25, 4.9]}
  - {start: [0.0, 6.5], end: [1.35, 6.5]}
  - {start: [2.45, 6.5], end: [4.25, 6.5]}
  - {start: [5.85, 6.85], end: [8.15, 6.85]}
  - {start: [9.25, 6.85], end: [10.0, 6.85]}
  - {start: [5.85, 3.6], end: [6.1, 3.6]}
  - {start: [7.2, 3.6], end: [10.0, 3.6]}
  - {start: [5.85, 3.6], end: [5.85, 4.9]}
  - {start: [5.85, 0.0], end: [5.85, 3.6]}
objects:
  - {category: office_desk, position: [9.21, 9.53], yaw: 3.141592653589793, size: [1.43, 0.79, 0.75]}
  - {category: office_chair, position: [9.1, 8.615], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [7.92, 5.005], yaw: 3.141592653589793, size: [1.19, 1.01, 0.75]}
  - {category: breakfast_chair, position: [6.985, 5.005], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [8.865, 5.005], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [8.26, 1.56], yaw: 0.0, size: [1.37, 0.62, 0.75]}
  - {category: office_chair, position: [8.13, 2.2], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: sofa, position: [5.355, 1.14], yaw: 1.5707963267948966, size: [2.13, 0.89, 0.85]}
  - {category: coffee_table, position: [3.94, 1.14], yaw: 1.5707963267948966, size: [0.96, 0.6, 0.45]}
  - {category: office_desk, position: [2.455, 8.11], yaw: -1.5707963267948966, size: [1.39, 0.69, 0.75]}
  - {category: office_chair, position: [3.13, 8.09], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [1.765, 8.11], yaw: 1.5707963267948966, size: [1.39, 0.69, 0.75]}
  - {category: office_chair, position: [1.05, 8.14], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [6.185, 9.33], yaw: -1.5707963267948966, size: [1.19, 0.57, 1.62]}
  - {category: obstacle, position: [8.44, 3.365], yaw: 3.141592653589793, size: [0.8, 0.37, 1.76]}
  - {category: obstacle, position: [4.15, 4.58], yaw: 3.141592653589793, size: [0.93, 0.54, 1.31]}
robot:
  start: [8.175, 0.775, 1.415]
