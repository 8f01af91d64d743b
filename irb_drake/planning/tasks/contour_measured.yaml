# Deburring a cast edge measured by a touch probe (casting_edge.csv, 180 points):
# a periodic smoothing spline within 0.1 mm of the points; tilt, turn and position free.
name: contour_measured
description: "Measured cast edge (CSV, smoothed within 0.1 mm), lap 10-12 s, tilt, turn and position free"
path:
  kind: contour_csv
  file: casting_edge.csv      # relative to this file
  tolerance_mm: 0.1          # the fit stays this close to every measured point
lap_time_s: {min_s: 10.0, max_s: 12.0}
