format: rasls-scene/1
name: office_val_02
bounds: [[0.0, 0.0], [9.5, 9.5]]
walls:
  - {start: [0.0, 0.0], end: [9.5, 0.0], thickness: 0.15}
  - {start: [9.5, 0.0], end: [9.5, 9.5], thickness: 0.15}
  - {start: [9.5, 9.5], end: [0.0, 9.5], thickness: 0.15}
  - {start: [0.0, 9.5], end: [0.0, 0.0], thickness: 0.15}
  - {start: [4.4, 0.0], end: [4.4, 0.95]}
  - {start: [4.4, 2.05], end: [4.4, 3.3]}
  - {start: [4.4, 3.3], end: [4.4, 3.8]}
  - {start: [4.4, 4.9], end: [4.4, 5.35]}
  - {start: [4.4, 5.35], end: [6.0, 5.35]}
  - {start: [6.0, 0.0], end: [6.0, 0.55]}
  - {start: [6.0, 1.65], end: [6.0, 3.75]}
  - {start: [6.0, 5.35], end: [6.8, 5.35]}
  - {start: [7.9, 5.35], end: [9.5, 5.35]}
  - {start: [6.0, 3.75], end: [7.65, 3.75]}
  - {start: [8.75, 3.75], end: [9.5, 3.75]}
  - {start: [0.0, 3.3], end: [1.4, 3.3]}
  - {start: [2.5, 3.3], end: [4.4, 3.3]}
  - {start: [0.0, 6.4], end: [1.2, 6.4]}
  - {start: [2.3, 6.4], end: [4.4, 6.4]}
  - {start: [4.4, 5.35], end: [4.4, 6.4]}
  - {start: [4.4, 6.4], end: [4.4, 9.5]}
objects:
  - {category: obstacle, position: [4.71, 0.33], yaw: 0.0, size: [0.52, 0.51, 1.41]}
  - {category: sofa, position: [0.505, 0.92], yaw: -1.5707963267948966, size: [1.69, 0.86, 0.85]}
  - {category: coffee_table, position: [1.855, 0.92], yaw: -1.5707963267948966, size: [1.03, 0.54, 0.45]}
  - {category: sofa, position: [3.035, 0.92], yaw: 1.5707963267948966, size: [1.69, 0.86, 0.85]}
  - {category: office_desk, position: [3.98, 8.775], yaw: 1.5707963267948966, size: [1.3, 0.74, 0.75]}
  - {category: office_chair, position: [3.07, 8.765], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [5.94, 9.045], yaw: 3.141592653589793, size: [1.47, 0.76, 0.75]}
  - {category: office_chair, position: [5.88, 8.115], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [9.08, 0.845], yaw: 1.5707963267948966, size: [1.54, 0.69, 0.75]}
  - {category: office_chair, position: [8.395, 0.965], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: breakfast_table, position: [9.085, 8.35], yaw: 1.5707963267948966, size: [0.82, 0.68, 0.75]}
  - {category: breakfast_chair, position: [9.085, 9.2], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [9.085, 7.49], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [8.445, 8.35], yaw: 0.0, size: [0.45, 0.45, 0.9]}
  - {category: obstacle, position: [2.85, 4.835], yaw: 0.0, size: [0.66, 0.53, 1.62]}
  - {category: office_desk, position: [4.755, 6.065], yaw: -1.5707963267948966, size: [1.33, 0.61, 0.75]}
  - {category: office_chair, position: [5.49, 5.985], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [6.565, 3.535], yaw: 3.141592653589793, size: [1.03, 0.33, 1.99]}
  - {category: obstacle, position: [9.155, 5.695], yaw: 0.0, size: [0.54, 0.59, 1.5]}
robot:
  start: [3.725, 7.325, 1.296]
