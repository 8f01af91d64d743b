# The demo cycle (docs/user_guide.md, Work cycles): a 300 x 200 mm plate with
# an outer rounded-rectangle bead and two 25 mm hole circles, glued by the
# six-axis cell over a table. One placement of the plate serves all three.
name: demo_part
description: "A 300 x 200 mm plate: an outer bead (30 mm corners) and two hole circles (r 25 mm), six axes, over a table"
task:
  model: arm6
  cell: {boxes: [{name: table, size_mm: [800, 600, 40], centre_mm: [700, 0, -320]}]}
beads:
  - name: outer
    path: {kind: rounded_polygon, corner_radius_mm: 30.0,
           vertices_mm: [[-150, -100], [150, -100], [150, 100], [-150, 100]]}
    lap_time_s: {min_s: 12.0, max_s: 16.0}
  - name: hole_left
    path: {kind: circle, radius_mm: 25.0}
    offset_mm: [-80.0, 0.0]
    lap_time_s: {min_s: 3.0, max_s: 5.0}
  - name: hole_right
    path: {kind: circle, radius_mm: 25.0}
    offset_mm: [80.0, 0.0]
    lap_time_s: {min_s: 3.0, max_s: 5.0}
home_deg: [0.0, 0.0, 0.0, 0.0, 30.0, 0.0]
approach_mm: 50.0
retract_mm: 50.0
cycle_time_s: {min_s: 25.0, max_s: 40.0}
