# The same circle with a post beside the forearm's side of the free optimum
# (its face 205 mm from the path's plane of symmetry, the forearm passing at
# about 120 mm).
name: guard_beside_forearm
description: "Circle r 120 mm, lap 10-12 s, lead 10 deg, six axes, a post beside the forearm"
path: {kind: circle, radius_mm: 120.0}
lap_time_s: {min_s: 10.0, max_s: 12.0}
model: arm6
tool: {lead_deg: 10.0}
cell: {boxes: [{name: post, size_mm: [300, 150, 500], centre_mm: [500, -280, 550]}]}
