format: rasls-scene/1
name: office_train_15
bounds: [[0.0, 0.0], [12.0, 13.0]]
walls:
  - {start: [0.0, 0.0], end: [12.0, 0.0], thickness: 0.15}
  - {start: [12.0, 0.0], end: [12.0, 13.0], thickness: 0.15}
  - {start: [12.0, 13.0], end: [0.0, 13.0], thickness: 0.15}
  - {start: [0.0, 13.0], end: [0.0, 0.0], thickness: 0.15}
  - {start: [5.65, 0.0], end: [5.65, 2.7]}
  - {start: [5.65, 3.8], end: [5.65, 4.65]}
  - {start: [5.65, 4.65], end: [5.65, 5.75]}
  - {start: [5.65, 6.85], end: [5.65, 9.45]}
  - {start: [5.65, 9.45], end: [5.65, 11.0]}
  - {start: [5.65, 12.1], end: [5.65, 13.0]}
  - {start: [7.25, 0.0], end: [7.25, 0.5]}
  - {start: [7.25, 1.6], end: [7.25, 4.65]}
  - {start: [7.25, 4.65], end: [7.25, 5.7]}
  - {start: [7.25, 6.8], end: [7.25, 9.45]}
  - {start: [7.25, 9.45], end: [7.25, 10.4]}
  - {start: [7.25, 11.5], end: [7.25, 13.0]}
  - {start: [0.0, 4.65], end: [5.65, 4.65]}
  - {start: [0.0, 9.45], end: [5.65, 9.45]}
  - {start: [7.25, 4.65], end: [8.05, 4.65]}
  - {start: [9.15, 4.65], end: [12.0, 4.65]}
  - {start: [7.25, 9.45], end: [12.0, 9.45]}
objects:
  - {category: breakfast_table, position: [1.88, 2.69], yaw: 0.0, size: [1.19, 1.12, 0.75]}
  - {category: breakfast_chair, position: [1.88, 3.63], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [1.88, 1.78], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: sofa, position: [4.02, 7.31], yaw: 1.5707963267948966, size: [2.04, 0.88, 0.85]}
  - {category: coffee_table, position: [2.825, 7.31], yaw: 1.5707963267948966, size: [1.2, 0.55, 0.45]}
  - {category: sofa, position: [1.56, 7.31], yaw: -1.5707963267948966, size: [2.04, 0.88, 0.85]}
  - {category: sofa, position: [3.12, 12.51], yaw: 3.141592653589793, size: [1.72, 0.83, 0.85]}
  - {category: coffee_table, position: [3.12, 11.31], yaw: 3.141592653589793, size: [0.99, 0.55, 0.45]}
  - {category: office_desk, position: [11.21, 0.46], yaw: 0.0, size: [1.43, 0.77, 0.75]}
  - {category: office_chair, position: [11.32, 1.345], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [11.565, 6.81], yaw: 1.5707963267948966, size: [1.27, 0.72, 0.75]}
  - {category: office_chair, position: [10.765, 6.88], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [11.59, 10.96], yaw: 1.5707963267948966, size: [1.41, 0.67, 0.75]}
  - {category: office_chair, position: [10.655, 10.9], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [5.315, 1.45], yaw: 1.5707963267948966, size: [1.1, 0.57, 1.48]}
  - {category: obstacle, position: [5.375, 4.92], yaw: 0.0, size: [0.45, 0.44, 2.0]}
  - {category: obstacle, position: [2.06, 9.72], yaw: 0.0, size: [0.89, 0.44, 1.73]}
  - {category: office_desk, position: [11.215, 4.25], yaw: 3.141592653589793, size: [1.42, 0.7, 0.75]}
  - {category: office_chair, position: [11.165, 3.54], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [7.685, 8.76], yaw: -1.5707963267948966, size: [1.28, 0.77, 0.75]}
  - {category: office_chair, position: [8.57, 8.67], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [9.385, 11.08], yaw: 1.5707963267948966, size: [1.43, 0.61, 0.75]}
  - {category: office_chair, position: [8.54, 11.06], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [5.39, 9.115], yaw: 1.5707963267948966, size: [0.57, 0.42, 1.41]}
  - {category: obstacle, position: [0.375, 10.075], yaw: -1.5707963267948966, size: [1.15, 0.6, 1.86]}
  - {category: office_desk, position: [9.34, 6.64], yaw: 1.5707963267948966, size: [1.33, 0.66, 0.75]}
  - {category: office_chair, position: [8.52, 6.68], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [10.75, 9.12], yaw: 3.141592653589793, size: [0.93, 0.56, 1.71]}
robot:
  start: [11.325, 2.775, -0.622]
