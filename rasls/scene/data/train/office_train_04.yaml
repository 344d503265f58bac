format: rasls-scene/1
name: office_train_04
bounds: [[0.0, 0.0], [13.5, 11.0]]
walls:
  - {start: [0.0, 0.0], end: [13.5, 0.0], thickness: 0.15}
  - {start: [13.5, 0.0], end: [13.5, 11.0], thickness: 0.15}
  - {start: [13.5, 11.0], end: [0.0, 11.0], thickness: 0.15}
  - {start: [0.0, 11.0], end: [0.0, 0.0], thickness: 0.15}
  - {start: [3.2, 0.0], end: [3.2, 1.5]}
  - {start: [3.2, 2.6], end: [3.2, 5.6]}
  - {start: [0.0, 5.6], end: [1.55, 5.6]}
  - {start: [2.65, 5.6], end: [3.2, 5.6]}
  - {start: [6.65, 0.0], end: [6.65, 0.7]}
  - {start: [6.65, 1.8], end: [6.65, 5.6]}
  - {start: [3.2, 5.6], end: [6.65, 5.6]}
  - {start: [9.85, 0.0], end: [9.85, 5.6]}
  - {start: [6.65, 5.6], end: [7.55, 5.6]}
  - {start: [8.65, 5.6], end: [9.85, 5.6]}
  - {start: [9.85, 5.6], end: [11.9, 5.6]}
  - {start: [13.0, 5.6], end: [13.5, 5.6]}
  - {start: [3.2, 5.6], end: [3.2, 9.35]}
  - {start: [3.2, 10.45], end: [3.2, 11.0]}
  - {start: [6.65, 5.6], end: [6.65, 11.0]}
  - {start: [9.85, 5.6], end: [9.85, 6.75]}
  - {start: [9.85, 7.85], end: [9.85, 11.0]}
objects:
  - {category: office_desk, position: [1.56, 3.275], yaw: 0.0, size: [1.45, 0.71, 0.75]}
  - {category: office_chair, position: [1.43, 4.12], yaw: -1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [1.56, 2.565], yaw: 3.141592653589793, size: [1.45, 0.71, 0.75]}
  - {category: office_chair, position: [1.43, 1.84], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [5.14, 3.63], yaw: 1.5707963267948966, size: [1.48, 0.66, 0.75]}
  - {category: office_chair, position: [4.28, 3.63], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [9.41, 2.47], yaw: 1.5707963267948966, size: [1.4, 0.78, 0.75]}
  - {category: office_chair, position: [8.61, 2.49], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: sofa, position: [11.67, 1.355], yaw: 0.0, size: [2.06, 0.81, 0.85]}
  - {category: coffee_table, position: [11.67, 2.795], yaw: 0.0, size: [1.14, 0.51, 0.45]}
  - {category: sofa, position: [11.67, 4.245], yaw: 3.141592653589793, size: [2.06, 0.81, 0.85]}
  - {category: breakfast_table, position: [0.625, 7.99], yaw: -1.5707963267948966, size: [1.17, 1.1, 0.75]}
  - {category: breakfast_chair, position: [0.625, 6.985], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [0.625, 8.885], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_table, position: [4.655, 8.64], yaw: -1.5707963267948966, size: [0.99, 0.93, 0.75]}
  - {category: breakfast_chair, position: [4.655, 7.755], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [4.655, 9.555], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [5.57, 8.64], yaw: 3.141592653589793, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_table, position: [7.725, 7.5], yaw: 1.5707963267948966, size: [0.85, 0.65, 0.75]}
  - {category: breakfast_chair, position: [7.725, 8.335], yaw: -1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: breakfast_chair, position: [7.725, 6.755], yaw: 1.5707963267948966, size: [0.45, 0.45, 0.9]}
  - {category: office_desk, position: [10.66, 10.555], yaw: 3.141592653589793, size: [1.52, 0.74, 0.75]}
  - {category: office_chair, position: [10.74, 9.635], yaw: 1.5707963267948966, size: [0.5, 0.5, 1.0]}
  - {category: office_desk, position: [4.43, 1.42], yaw: -1.5707963267948966, size: [1.27, 0.66, 0.75]}
  - {category: office_chair, position: [5.15, 1.45], yaw: 3.141592653589793, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [1.37, 10.68], yaw: 3.141592653589793, size: [0.66, 0.49, 1.83]}
  - {category: obstacle, position: [3.495, 5.885], yaw: -1.5707963267948966, size: [0.47, 0.49, 1.22]}
  - {category: obstacle, position: [7.005, 10.64], yaw: 3.141592653589793, size: [0.61, 0.57, 1.31]}
  - {category: office_desk, position: [13.055, 7.89], yaw: 1.5707963267948966, size: [1.57, 0.74, 0.75]}
  - {category: office_chair, position: [12.165, 8.03], yaw: 0.0, size: [0.5, 0.5, 1.0]}
  - {category: obstacle, position: [8.21, 4.405], yaw: 0.0, size: [1.07, 0.41, 1.71]}
  - {category: obstacle, position: [6.0, 5.875], yaw: 0.0, size: [1.2, 0.45, 1.95]}
  - {category: obstacle, position: [10.29, 5.92], yaw: 0.0, size: [0.78, 0.54, 1.5]}
robot:
  start: [12.325, 9.675, 2.64]
