format: rasls-scene/1
name: office_train_10
bounds: [[0.0, 0.0], [13.5, 9.0]]
walls:
  - {start: [0.0, 0.0], end: [13.5, 0.0], thickness: 0.15}
  - {start: [13.5, 0.0], end: [13.5, 9.0], thickness: 0.15}
  - {start: [13.5, 9.0], end: [0.0, 9.0], thickness: 0.15}
  - {start: [0.0, 9.0], end: [0.0, 0.0], thickness: 0.15}
  - {start: [3.3, 0.0], end: [3.3, 0.7]}
  - {start: [3.3, 1.8], end: [3.3, 4.8]}
  - {start: [0.0, 4.8], end: [0.65, 4.8]}
  - {start: [1.75, 4.8], end: [3.3, 4.8]}
  - {start: [6.85, 0.0], end: [6.85, 1.5]}
  - {start: [6.85, 2.6], end: [6.85, 4.8]}
  - {start: [3.3, 4.8], end: [4.8, 4.8]}
  - {start: [5.9, 4.8], end: [6.85, 4.8]}
  - {start: [10.25, 0.0], end: [10.25, 2.95]}
  - {start: [10.25, 4.05], end: [10.25, 4.8]}
  - {start: [6.85, 4.8], end: [10.25, 4.8]}
  - {start: [10.25, 4.8], end: [11.8, 4.8]}
  - {start: [12.9, 4.8], end: [13.5, 4.8]}
  - {start: [3.3, 4.8], end: [3.3, 5.95]}
  - {start: [3.3, 7.05], end: [3.3, 9.0]}
  - {start: [6.85, 4.8], end: [6.85, 5.45]}
  - {start: [6.85, 6.55], end: [6.85, 9.0]}
  - {start: [10.25, 4.8], end: [10.25, 6.25]}
  - {start: [10.25, 7.35], end: [10.25, 9.0]}
objects:
  - {category: sofa, position: [0.515, 2.03], yaw: -1.5707963267948966, size: [2.11, 0.88, 0.85]}
  - {category: coffee_table, position: [1.87, 2.03], yaw: -1.5707963267948966, size: [1.04, 0.57, 0.45]}
  - {category: office_desk, position: [4.85, 2.705], yaw: 0.0, size: [1.28, 0.67, 0.75]}
  - {category: office_chair, position: [4.84, 3.42], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [8.44, 2.93], yaw: 0.0, size: [1.36, 0.78, 0.75]}
  - {category: office_chair, position: [8.42, 3.69], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [8.44, 2.15], yaw: 3.141592653589793, size: [1.36, 0.78, 0.75]}
  - {category: office_chair, position: [8.53, 1.42], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [11.355, 0.435], yaw: 0.0, size: [0.9, 0.72, 0.75]}
  - {category: breakfast_chair, position: [12.145, 0.435], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [10.525, 0.435], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [11.355, 1.235], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: sofa, position: [1.165, 8.505], yaw: 3.141592653589793, size: [2.18, 0.84, 0.85]}
  - {category: coffee_table, position: [1.165, 7.015], yaw: 3.141592653589793, size: [0.95, 0.58, 0.45]}
  - {category: sofa, position: [5.725, 8.48], yaw: 3.141592653589793, size: [2.15, 0.89, 0.85]}
  - {category: coffee_table, position: [5.725, 7.18], yaw: 3.141592653589793, size: [1.05, 0.59, 0.45]}
  - {category: breakfast_table, position: [8.79, 6.81], yaw: 1.5707963267948966, size: [1.16, 0.9, 0.75]}
  - {category: breakfast_chair, position: [8.79, 7.71], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [8.79, 5.83], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [13.11, 7.3], yaw: 1.5707963267948966, size: [1.54, 0.63, 0.75]}
  - {category: office_chair, position: [12.235, 7.32], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [2.725, 4.47], yaw: 3.141592653589793, size: [1.05, 0.56, 1.54]}
  - {category: office_desk, position: [4.97, 0.42], yaw: 0.0, size: [1.41, 0.69, 0.75]}
  - {category: office_chair, position: [4.92, 1.215], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [12.07, 2.905], yaw: 3.141592653589793, size: [1.11, 0.41, 1.78]}
  - {category: obstacle, position: [6.635, 4.41], yaw: 1.5707963267948966, size: [0.68, 0.33, 1.77]}
  - {category: obstacle, position: [6.555, 2.97], yaw: 1.5707963267948966, size: [0.44, 0.49, 1.4]}
robot:
  start: [5.675, 5.775, 0.566]
