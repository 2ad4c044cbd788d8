# Tomato monoculture (the authors' greenhouse11): four rows of eleven tomato plants, 1.5 m apart,
# with varied geometry and ripeness (each plant's seed sets its height, foliage and truss colours).
name: mono
description: Tomato monoculture - four rows of tomato plants of varied geometry and ripeness
seed: 11
robot_start:
  position: [-3.3, 0.25]
  yaw_deg: 0
walls:
  - {name: north, center: [0, 4.1], length_m: 8, thickness_m: 0.2, height_m: 2.8}
  - {name: south, center: [0, -4.1], length_m: 8, thickness_m: 0.2, height_m: 2.8}
  - {name: east, center: [4.1, 0], yaw_deg: 90, length_m: 8, thickness_m: 0.2, height_m: 2.8}
  - {name: west, center: [-4.1, 0], yaw_deg: 90, length_m: 8, thickness_m: 0.2, height_m: 2.8}
rows:
  - {name: row_1, crop: tomato, start: [-2.5, -2], spacing_m: 0.5, count: 11}
  - {name: row_2, crop: tomato, start: [-2.5, -0.5], spacing_m: 0.5, count: 11}
  - {name: row_3, crop: tomato, start: [-2.5, 1], spacing_m: 0.5, count: 11}
  - {name: row_4, crop: tomato, start: [-2.5, 2.5], spacing_m: 0.5, count: 11}
