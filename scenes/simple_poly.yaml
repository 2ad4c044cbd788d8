# Simple polyculture (the authors' greenhouse12): one crop per row - tomato, eggplant, red bell
# pepper and orange bell pepper - eleven plants each, rows 1.5 m apart.
name: simple_poly
description: Simple polyculture - rows of tomato, eggplant, red and orange bell pepper
seed: 12
robot_start:
  position: [-3.3, 0.25]
  yaw_deg: 0
walls:
  - {name: north, center: [0, 4.1], length_m: 8, thickness_m: 0.2, height_m: 2.8}
  - {name: south, center: [0, -4.1], length_m: 8, thickness_m: 0.2, height_m: 2.8}
  - {name: east, center: [4.1, 0], yaw_deg: 90, length_m: 8, thickness_m: 0.2, height_m: 2.8}
  - {name: west, center: [-4.1, 0], yaw_deg: 90, length_m: 8, thickness_m: 0.2, height_m: 2.8}
rows:
  - {name: tomato, crop: tomato, start: [-2.5, -2], spacing_m: 0.5, count: 11}
  - name: eggplant
    crop: eggplant
    start: [-2.5, -0.5]
    spacing_m: 0.5
    count: 11
    yaws_deg: [0, 0, 0, 0, 0, 0, 89.95, 89.95, 89.95, 89.95, 89.95]
  - name: red_pepper
    crop: bell_pepper
    variety: red
    start: [-2.5, 1]
    spacing_m: 0.5
    count: 11
    yaws_deg: [0, 0, 89.95, 89.95, 179.91, 179.91, -89.95, -89.95, 28.65, 28.65, 179.91]
  - name: orange_pepper
    crop: bell_pepper
    variety: orange
    start: [-2.5, 2.5]
    spacing_m: 0.5
    count: 11
    yaws_deg: [0, 0, 89.95, 89.95, 179.91, 179.91, 28.65, 28.65, -89.95, -89.95, 179.91]
