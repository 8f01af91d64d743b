"""irb_drake: energy-efficient motion planning for an ABB IRB 1600 on Drake.

Subpackages, imports pointing one way only:

    robot/      the robot data, URDF, MultibodyPlant, kinematics, friction, dynamics
    planning/   task, paths, profiles, energy, constraints, the program, the search
    execution/  settings, controller, ABB baseline, the simulated Diagram, motions
    output/     files, plan and execution reports, plots, RAPID, animation

Each may import the ones above it, never one below.
"""
