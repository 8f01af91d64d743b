# A six-axis glue circle under a guard: a 200 x 400 x 150 mm box standing where
# the cell without it puts the wrist (the optimum of this circle without the box
# holds the wrist at x 0.50-0.70 m, z 0.54-0.67 m). Most of the start box then
# collides: the search screens the whole range and plans above the guard.
name: guard_over_wrist
description: "Circle r 120 mm, lap 10-12 s, lead 10 deg, six axes, a guard box over the free optimum's wrist"
path: {kind: circle, radius_mm: 120.0}
lap_time_s: {min_s: 10.0, max_s: 12.0}
model: arm6
tool: {lead_deg: 10.0}
cell: {boxes: [{name: guard, size_mm: [200, 400, 150], centre_mm: [650, 0, 720]}]}
