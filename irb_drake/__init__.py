"""irb_drake: energy-efficient motion planning for an ABB IRB 1600 on Drake.

Data flows one way: robot data -> plant, kinematics, friction -> dynamics ->
(paths, profiles, energy, planner) -> (controller, baseline, simulation) -> report.
"""
