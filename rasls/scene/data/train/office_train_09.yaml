format: rasls-scene/1
name: office_train_09
bounds: [[0.0, 0.0], [13.0, 9.5]]
walls:
  - {start: [0.0, 0.0], end: [13.0, 0.0], thickness: 0.15}
  - {start: [13.0, 0.0], end: [13.0, 9.5], thickness: 0.15}
  - {start: [13.0, 9.5], end: [0.0, 9.5], thickness: 0.15}
  - {start: [0.0, 9.5], end: [0.0, 0.0], thickness: 0.15}
  - {start: [0.0, 3.15], end: [1.65, 3.15]}
  - {start: [2.75, 3.15], end: [3.45, 3.15]}
  - {start: [6.75, 0.0], end: [6.75, 1.3]}
  - {start: [6.75, 2.4], end: [6.75, 3.15]}
  - {start: [3.45, 3.15], end: [5.05, 3.15]}
  - {start: [6.15, 3.15], end: [6.75, 3.15]}
  - {start: [9.95, 0.0], end: [9.95, 0.6]}
  - {start: [9.95, 1.7], end: [9.95, 3.15]}
  - {start: [6.75, 3.15], end: [8.15, 3.15]}
  - {start: [9.25, 3.15], end: [9.95, 3.15]}
  - {start: [9.95, 3.15], end: [10.3, 3.15]}
  - {start: [11.4, 3.15], end: [13.0, 3.15]}
  - {start: [3.45, 3.15], end: [3.45, 6.4]}
  - {start: [6.75, 3.15], end: [6.75, 3.4]}
  - {start: [6.75, 4.5], end: [6.75, 6.4]}
  - {start: [3.45, 6.4], end: [6.75, 6.4]}
  - {start: [6.75, 6.4], end: [7.3, 6.4]}
  - {start: [8.4, 6.4], end: [9.95, 6.4]}
  - {start: [9.95, 6.4], end: [13.0, 6.4]}
  - {start: [3.45, 6.4], end: [3.45, 7.8]}
  - {start: [3.45, 8.9], end: [3.45, 9.5]}
  - {start: [6.75, 6.4], end: [6.75, 9.5]}
objects:
  - {category: breakfast_table, position: [1.175, 0.535], yaw: 0.0, size: [1.05, 0.92, 0.75]}
  - {category: breakfast_chair, position: [2.09, 0.535], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [0.3, 0.535], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.175, 1.395], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [5.05, 0.395], yaw: 0.0, size: [1.32, 0.64, 0.75]}
  - {category: office_chair, position: [5.05, 1.245], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [12.6, 0.7], yaw: 1.5707963267948966, size: [1.25, 0.65, 0.75]}
  - {category: office_chair, position: [11.735, 0.69], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [0.45, 4.265], yaw: -1.5707963267948966, size: [0.96, 0.75, 0.75]}
  - {category: breakfast_chair, position: [0.45, 3.425], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [0.45, 5.135], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.145, 4.265], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [3.81, 4.88], yaw: -1.5707963267948966, size: [1.52, 0.62, 0.75]}
  - {category: office_chair, position: [4.69, 4.92], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [8.14, 4.77], yaw: -1.5707963267948966, size: [1.4, 0.8, 0.75]}
  - {category: office_chair, position: [8.91, 4.79], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [12.465, 4.395], yaw: 1.5707963267948966, size: [1.08, 0.92, 0.75]}
  - {category: breakfast_chair, position: [12.465, 5.385], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [12.465, 3.425], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: sofa, position: [1.09, 9.01], yaw: 3.141592653589793, size: [2.03, 0.83, 0.85]}
  - {category: coffee_table, position: [1.09, 7.725], yaw: 3.141592653589793, size: [1.13, 0.52, 0.45]}
  - {category: office_desk, position: [6.07, 6.805], yaw: 0.0, size: [1.26, 0.71, 0.75]}
  - {category: office_chair, position: [5.96, 7.56], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [12.475, 8.39], yaw: 1.5707963267948966, size: [0.92, 0.9, 0.75]}
  - {category: breakfast_chair, position: [12.475, 9.2], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [12.475, 7.51], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [11.645, 8.39], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: obstacle, position: [7.095, 0.34], yaw: 0.0, size: [0.59, 0.53, 1.32]}
  - {category: obstacle, position: [6.41, 5.12], yaw: 1.5707963267948966, size: [0.71, 0.58, 1.89]}
  - {category: obstacle, position: [5.0, 9.2], yaw: 3.141592653589793, size: [1.07, 0.45, 1.7]}
  - {category: obstacle, position: [2.34, 4.76], yaw: 1.5707963267948966, size: [0.63, 0.4, 1.72]}
  - {category: obstacle, position: [3.765, 6.985], yaw: -1.5707963267948966, size: [1.07, 0.53, 1.56]}
robot:
  start: [1.525, 5.825, 1.921]
