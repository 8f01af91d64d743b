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

import os

# One BLAS thread per process, unless the user set it: the planner's matrices
# are small (tens to hundreds of rows), and OpenBLAS's own threads only contend
# with a sweep's worker processes for the cores (measured on 2 cores: each of 2
# workers solved a 24-knot spline start 2.4x slower with them; one process
# alone, no faster). Set here because OpenBLAS reads it once, when numpy loads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
