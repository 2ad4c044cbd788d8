# Complex polyculture (the authors' greenhouse10): two columns of four rows with a central aisle.
# West column: lettuce, eggplant, green bell pepper, tomato; east column: lettuce, red bell pepper,
# orange bell pepper, strawberries on a raised table. Lettuce grows in raised planters.
name: complex_poly
description: Complex polyculture - tomato, eggplant, green, red and orange bell pepper, lettuce and strawberries in raised planters
seed: 10
robot_start:
  position: [0, 0]
  yaw_deg: 90
walls:
  - {name: north, center: [0, 4.5], length_m: 9.1, thickness_m: 0.3, height_m: 2.8}
  - {name: south, center: [0, -4.5], length_m: 9.1, thickness_m: 0.3, height_m: 2.8}
  - {name: east, center: [4.5, 0], yaw_deg: 90, length_m: 9.1, thickness_m: 0.3, height_m: 2.8}
  - {name: west, center: [-4.5, 0], yaw_deg: 90, length_m: 9.1, thickness_m: 0.3, height_m: 2.8}
tables:
  - {name: strawberry_table, center: [2, -2.5], length_m: 2.2, width_m: 0.6, top_height_m: 0.35, top_thickness_m: 0.1}
  - {name: lettuce_planter_west, center: [-2, 2.5], length_m: 0.8, width_m: 0.45, top_height_m: 0.3}
  - {name: lettuce_planter_east, center: [2, 2.5], length_m: 0.8, width_m: 0.45, top_height_m: 0.3}
rows:
  - {name: eggplant_west, crop: eggplant, start: [-3, 0.5], spacing_m: 0.5, count: 5}
  - {name: green_pepper_west, crop: bell_pepper, variety: green, start: [-3, -1], spacing_m: 0.5, count: 5}
  - {name: tomato_west, crop: tomato, start: [-3, -2.5], spacing_m: 0.5, count: 5}
  - {name: red_pepper_east, crop: bell_pepper, variety: red, start: [1, 0.5], spacing_m: 0.5, count: 5}
  - {name: orange_pepper_east, crop: bell_pepper, variety: orange, start: [1, -1], spacing_m: 0.5, count: 5}
  - name: strawberry_east
    crop: strawberry
    table: strawberry_table
    start: [1, -2.5]
    spacing_m: 0.5
    count: 5
    yaws_deg: [0, 89.95, 0, 180, 0]
plants:
  - {crop: lettuce, position: [-2, 2.5], table: lettuce_planter_west, row: lettuce}
  - {crop: lettuce, position: [2, 2.5], table: lettuce_planter_east, row: lettuce}
