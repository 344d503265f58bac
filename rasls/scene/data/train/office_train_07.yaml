format: rasls-scene/1
name: office_train_07
bounds: [[0.0, 0.0], [12.0, 13.5]]
walls:
  - {start: [0.0, 0.0], end: [12.0, 0.0], thickness: 0.15}
  - {start: [12.0, 0.0], end: [12.0, 13.5], thickness: 0.15}
  - {start: [12.0, 13.5], end: [0.0, 13.5], thickness: 0.15}
  - {start: [0.0, 13.5], end: [0.0, 0.0], thickness: 0.15}
  - {start: [0.0, 3.3], end: [3.6, 3.3]}
  - {start: [4.7, 3.3], end: [5.75, 3.3]}
  - {start: [5.75, 0.0], end: [5.75, 0.5]}
  - {start: [5.75, 1.6], end: [5.75, 3.3]}
  - {start: [0.0, 6.7], end: [2.0, 6.7]}
  - {start: [3.1, 6.7], end: [5.75, 6.7]}
  - {start: [5.75, 3.3], end: [5.75, 5.0]}
  - {start: [5.75, 6.1], end: [5.75, 6.7]}
  - {start: [0.0, 10.0], end: [5.75, 10.0]}
  - {start: [5.75, 6.7], end: [5.75, 6.95]}
  - {start: [5.75, 8.05], end: [5.75, 10.0]}
  - {start: [5.75, 10.0], end: [5.75, 11.45]}
  - {start: [5.75, 12.55], end: [5.75, 13.5]}
  - {start: [5.75, 3.3], end: [9.7, 3.3]}
  - {start: [10.8, 3.3], end: [12.0, 3.3]}
  - {start: [5.75, 6.7], end: [8.4, 6.7]}
  - {start: [9.5, 6.7], end: [12.0, 6.7]}
  - {start: [5.75, 10.0], end: [9.4, 10.0]}
  - {start: [10.5, 10.0], end: [12.0, 10.0]}
objects:
  - {category: office_desk, position: [1.84, 1.9], yaw: 3.141592653589793, size: [1.38, 0.8, 0.75]}
  - {category: office_chair, position: [1.83, 1.05], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: sofa, position: [0.51, 4.39], yaw: -1.5707963267948966, size: [2.08, 0.87, 0.85]}
  - {category: coffee_table, position: [2.015, 4.39], yaw: -1.5707963267948966, size: [1.12, 0.56, 0.45]}
  - {category: breakfast_table, position: [2.74, 9.51], yaw: 3.141592653589793, size: [1.06, 0.88, 0.75]}
  - {category: breakfast_chair, position: [1.77, 9.51], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [3.64, 9.51], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: sofa, position: [3.51, 12.17], yaw: 3.141592653589793, size: [1.75, 0.82, 0.85]}
  - {category: coffee_table, position: [3.51, 11.06], yaw: 3.141592653589793, size: [0.96, 0.56, 0.45]}
  - {category: office_desk, position: [8.2, 1.74], yaw: 1.5707963267948966, size: [1.47, 0.6, 0.75]}
  - {category: office_chair, position: [7.51, 1.87], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [6.18, 4.075], yaw: -1.5707963267948966, size: [1.45, 0.76, 0.75]}
  - {category: office_chair, position: [6.95, 3.965], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [11.56, 7.37], yaw: 1.5707963267948966, size: [1.24, 0.73, 0.75]}
  - {category: office_chair, position: [10.705, 7.47], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: sofa, position: [11.515, 12.465], yaw: 1.5707963267948966, size: [1.92, 0.82, 0.85]}
  - {category: coffee_table, position: [10.26, 12.465], yaw: 1.5707963267948966, size: [0.97, 0.53, 0.45]}
  - {category: sofa, position: [8.885, 12.465], yaw: -1.5707963267948966, size: [1.92, 0.82, 0.85]}
  - {category: office_desk, position: [4.02, 0.42], yaw: 0.0, size: [1.43, 0.69, 0.75]}
  - {category: office_chair, position: [3.99, 1.325], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [4.05, 6.365], yaw: 3.141592653589793, size: [0.57, 0.57, 1.87]}
  - {category: obstacle, position: [4.26, 7.78], yaw: 0.0, size: [1.04, 0.56, 1.62]}
  - {category: office_desk, position: [11.565, 1.53], yaw: 1.5707963267948966, size: [1.46, 0.72, 0.75]}
  - {category: office_chair, position: [10.845, 1.55], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [9.1, 5.04], yaw: -1.5707963267948966, size: [1.51, 0.78, 0.75]}
  - {category: office_chair, position: [9.85, 5.02], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [8.7, 8.34], yaw: -1.5707963267948966, size: [1.46, 0.64, 0.75]}
  - {category: office_chair, position: [9.49, 8.21], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [8.06, 8.34], yaw: 1.5707963267948966, size: [1.46, 0.64, 0.75]}
  - {category: office_chair, position: [7.33, 8.41], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [7.27, 13.16], yaw: 3.141592653589793, size: [0.46, 0.53, 1.3]}
  - {category: obstacle, position: [0.515, 6.43], yaw: 3.141592653589793, size: [0.88, 0.44, 1.68]}
  - {category: obstacle, position: [1.19, 7.925], yaw: 0.0, size: [0.44, 0.31, 1.22]}
  - {category: obstacle, position: [6.04, 9.745], yaw: 3.141592653589793, size: [0.48, 0.41, 1.31]}
  - {category: obstacle, position: [11.72, 9.42], yaw: 1.5707963267948966, size: [1.06, 0.41, 1.5]}
robot:
  start: [10.275, 5.825, 0.469]
