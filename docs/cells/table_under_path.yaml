# The same circle over a table whose top (z 380 mm) is above where the free
# optimum puts the lowest point of the part (the tilted plate reaches down to
# about z 340 mm): the part must rise above the table.
name: table_under_path
description: "Circle r 120 mm, lap 10-12 s, lead 10 deg, six axes, a table under the path"
path: {kind: circle, radius_mm: 120.0}
lap_time_s: {min_s: 10.0, max_s: 12.0}
model: arm6
tool: {lead_deg: 10.0}
cell: {boxes: [{name: table, size_mm: [700, 700, 100], centre_mm: [700, 0, 330]}]}
