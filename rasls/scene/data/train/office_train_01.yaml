format: rasls-scene/1
name: office_train_01
bounds: [[0.0, 0.0], [11.0, 13.5]]
walls:
  - {start: [0.0, 0.0], end: [11.0, 0.0], thickness: 0.15}
  - {start: [11.0, 0.0], end: [11.0, 13.5], thickness: 0.15}
  - {start: [11.0, 13.5], end: [0.0, 13.5], thickness: 0.15}
  - {start: [0.0, 13.5], end: [0.0, 0.0], thickness: 0.15}
  - {start: [4.25, 0.0], end: [4.25, 1.25]}
  - {start: [4.25, 2.35], end: [4.25, 3.5]}
  - {start: [4.25, 3.5], end: [4.25, 4.5]}
  - {start: [4.25, 5.6], end: [4.25, 6.75]}
  - {start: [4.25, 6.75], end: [4.25, 7.1]}
  - {start: [4.25, 8.2], end: [4.25, 10.15]}
  - {start: [4.25, 10.15], end: [4.25, 11.5]}
  - {start: [4.25, 12.6], end: [4.25, 13.5]}
  - {start: [5.85, 0.0], end: [5.85, 1.85]}
  - {start: [5.85, 2.95], end: [5.85, 3.5]}
  - {start: [5.85, 3.5], end: [5.85, 4.75]}
  - {start: [5.85, 5.85], end: [5.85, 6.75]}
  - {start: [5.85, 6.75], end: [5.85, 7.45]}
  - {start: [5.85, 8.55], end: [5.85, 10.15]}
  - {start: [5.85, 10.15], end: [5.85, 11.85]}
  - {start: [5.85, 12.95], end: [5.85, 13.5]}
  - {start: [0.0, 3.5], end: [4.25, 3.5]}
  - {start: [0.0, 6.75], end: [4.25, 6.75]}
  - {start: [0.0, 10.15], end: [4.25, 10.15]}
  - {start: [5.85, 3.5], end: [7.9, 3.5]}
  - {start: [9.0, 3.5], end: [11.0, 3.5]}
  - {start: [5.85, 6.75], end: [7.9, 6.75]}
  - {start: [9.0, 6.75], end: [11.0, 6.75]}
  - {start: [5.85, 10.15], end: [11.0, 10.15]}
objects:
  - {category: sofa, position: [1.97, 0.52], yaw: 0.0, size: [2.11, 0.89, 0.85]}
  - {category: coffee_table, position: [1.97, 1.75], yaw: 0.0, size: [1.16, 0.55, 0.45]}
  - {category: breakfast_table, position: [2.08, 4.015], yaw: 0.0, size: [1.13, 0.93, 0.75]}
  - {category: breakfast_chair, position: [3.045, 4.015], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.095, 4.015], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [0.425, 7.43], yaw: -1.5707963267948966, size: [1.26, 0.7, 0.75]}
  - {category: office_chair, position: [1.345, 7.45], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [0.725, 13.05], yaw: 3.141592653589793, size: [1.3, 0.75, 0.75]}
  - {category: office_chair, position: [0.625, 12.315], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [8.36, 0.53], yaw: 0.0, size: [1.06, 0.91, 0.75]}
  - {category: breakfast_chair, position: [9.28, 0.53], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [7.41, 0.53], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [8.36, 1.335], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_table, position: [10.505, 4.715], yaw: 1.5707963267948966, size: [1.08, 0.84, 0.75]}
  - {category: breakfast_chair, position: [10.505, 5.615], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [10.505, 3.775], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [10.55, 7.56], yaw: 1.5707963267948966, size: [1.52, 0.75, 0.75]}
  - {category: office_chair, position: [9.695, 7.69], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: sofa, position: [7.85, 13.015], yaw: 3.141592653589793, size: [2.04, 0.82, 0.85]}
  - {category: coffee_table, position: [7.85, 11.605], yaw: 3.141592653589793, size: [1.02, 0.52, 0.45]}
  - {category: obstacle, position: [2.665, 8.33], yaw: -1.5707963267948966, size: [1.06, 0.57, 1.73]}
  - {category: obstacle, position: [4.01, 10.4], yaw: 1.5707963267948966, size: [0.4, 0.38, 1.54]}
  - {category: obstacle, position: [6.095, 6.42], yaw: -1.5707963267948966, size: [0.56, 0.39, 1.45]}
  - {category: office_desk, position: [7.86, 8.33], yaw: 1.5707963267948966, size: [1.23, 0.7, 0.75]}
  - {category: office_chair, position: [7.15, 8.22], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [3.745, 13.22], yaw: 3.141592653589793, size: [0.91, 0.41, 1.78]}
  - {category: obstacle, position: [7.27, 3.845], yaw: 0.0, size: [0.86, 0.59, 1.82]}
  - {category: obstacle, position: [6.31, 9.93], yaw: 3.141592653589793, size: [0.82, 0.34, 1.97]}
  - {category: obstacle, position: [10.605, 9.825], yaw: 3.141592653589793, size: [0.64, 0.55, 1.3]}
robot:
  start: [7.575, 2.075, 2.627]
