format: rasls-scene/1
name: office_val_03
bounds: [[0.0, 0.0], [9.0, 9.0]]
walls:
  - {start: [0.0, 0.0], end: [9.0, 0.0], thickness: 0.15}
  - {start: [9.0, 0.0], end: [9.0, 9.0], thickness: 0.15}
  - {start: [9.0, 9.0], end: [0.0, 9.0], thickness: 0.15}
  - {start: [0.0, 9.0], end: [0.0, 0.0], thickness: 0.15}
  - {start: [5.3, 6.0], end: [5.3, 7.05]}
  - {start: [5.3, 8.15], end: [5.3, 9.0]}
  - {start: [5.3, 3.45], end: [5.3, 4.6]}
  - {start: [5.3, 5.7], end: [5.3, 6.0]}
  - {start: [3.7, 3.45], end: [5.3, 3.45]}
  - {start: [3.7, 5.05], end: [3.7, 5.65]}
  - {start: [3.7, 6.75], end: [3.7, 9.0]}
  - {start: [0.0, 3.45], end: [1.5, 3.45]}
  - {start: [2.6, 3.45], end: [3.7, 3.45]}
  - {start: [0.0, 5.05], end: [0.65, 5.05]}
  - {start: [1.75, 5.05], end: [3.7, 5.05]}
  - {start: [5.3, 6.0], end: [9.0, 6.0]}
  - {start: [5.3, 3.0], end: [7.05, 3.0]}
  - {start: [8.15, 3.0], end: [9.0, 3.0]}
  - {start: [5.3, 3.0], end: [5.3, 3.45]}
  - {start: [5.3, 0.0], end: [5.3, 3.0]}
objects:
  - {category: obstacle, position: [3.97, 8.335], yaw: -1.5707963267948966, size: [1.18, 0.44, 1.24]}
  - {category: sofa, position: [8.48, 7.075], yaw: 1.5707963267948966, size: [2.05, 0.89, 0.85]}
  - {category: coffee_table, position: [7.28, 7.075], yaw: 1.5707963267948966, size: [1.18, 0.53, 0.45]}
  - {category: office_desk, position: [5.98, 3.385], yaw: 0.0, size: [1.26, 0.67, 0.75]}
  - {category: office_chair, position: [6.08, 4.2], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [7.29, 1.745], yaw: 3.141592653589793, size: [1.23, 0.63, 0.75]}
  - {category: office_chair, position: [7.3, 1.04], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [4.515, 0.45], yaw: 0.0, size: [1.47, 0.75, 0.75]}
  - {category: office_chair, position: [4.635, 1.375], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [1.965, 7.15], yaw: 1.5707963267948966, size: [0.94, 0.91, 0.75]}
  - {category: breakfast_chair, position: [1.965, 7.93], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.965, 6.24], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.08, 7.15], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [0.405, 0.725], yaw: -1.5707963267948966, size: [1.3, 0.66, 0.75]}
  - {category: office_chair, position: [1.175, 0.615], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [5.815, 6.275], yaw: 0.0, size: [0.93, 0.45, 1.64]}
robot:
  start: [7.775, 3.975, -2.967]
