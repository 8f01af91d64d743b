"""irb_drake: energy-efficient motion planning for an ABB IRB 1600 on Drake.

Subpackages, imports pointing one way only:

    robot/      the robot data, URDF, MultibodyPlant, kinematics, friction, dynamics
    planning/   task, paths, profiles, energy, constraints, the program, the search
    execution/  settings, controller, ABB baseline, the simulated Diagram, motions
    formats/    the file formats: task, result, robot and settings files, one owner each
    output/     files, plan and execution reports, plots, RAPID, animation
    commands/   the command line (irb-drake <command>, scripts/<command>.py)

Each may import the ones above it, never one below.
"""
