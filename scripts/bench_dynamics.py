"""Times the dynamics and prints the medians: inverse dynamics of one point
on the one-arm plant (float, AutoDiffXd), of a grid point by point, and of
the same grid in one call on the plant of one arm per point (float, Dual /
AutoDiffXd with 8 derivatives, the planner's z); the joint path of a grid in
float and with Duals; G(0) and M(0).

    python scripts/bench_dynamics.py [--points N] [--repeats K]
"""

import argparse
import statistics
import time

import numpy as np
from pydrake.autodiffutils import InitializeAutoDiff

from irb_drake.formats.robot_file import load_robot
from irb_drake.planning.problem.joint_path import joint_path
from irb_drake.planning.problem.paths import Circle
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import periodic_grid
from irb_drake.robot.dual import Dual
from irb_drake.robot.dynamics import Dynamics, GridDynamics
from irb_drake.robot.plant import make_robot

DERIVATIVES = 8   # the planner's decision vector: 5 coefficients, 3 placement values


def _median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description="Times the dynamics and prints the medians.")
    parser.add_argument("--points", type=int, default=30, help="grid points (default 30)")
    parser.add_argument("--repeats", type=int, default=50, help="timed repeats (default 50)")
    args = parser.parse_args()
    model, N, k = load_robot(), args.points, DERIVATIVES
    dynamics = Dynamics(make_robot(model))
    grid = GridDynamics(model, N)
    path = joint_path(model, Circle(0.15).tcp(periodic_grid(N),
                                              Placement(alpha=0.66, x_c=0.63, z_c=0.44)))
    q, v, a = path.q, path.dq, path.ddq
    rng = np.random.default_rng(0)
    duals = [Dual(x, rng.normal(size=x.shape + (k,))) for x in (q, v, a)]
    ad = [InitializeAutoDiff(x.value[0], x.grad[0]).ravel() for x in duals]
    placement = Dual.seed([0.66, 0.63, 0.44])
    rows = [
        ("one point, float", lambda: dynamics.inverse_dynamics(q[0], v[0], a[0], None), 1),
        (f"one point, AutoDiffXd({k})", lambda: dynamics.inverse_dynamics(*ad, None), 1),
        (f"{N} points one by one, float",
         lambda: [dynamics.inverse_dynamics(*x, None) for x in zip(q, v, a)], N),
        (f"{N} points in one call, float", lambda: grid.inverse_dynamics(q, v, a), N),
        (f"{N} points in one call, AutoDiffXd({k})", lambda: grid.inverse_dynamics(*duals), N),
        (f"joint path of {N} points, float", lambda: joint_path(
            model, Circle(0.15).tcp(periodic_grid(N), Placement(alpha=0.66, x_c=0.63,
                                                                z_c=0.44))), N),
        (f"joint path of {N} points, Dual(3)", lambda: joint_path(
            model, Circle(0.15).tcp(periodic_grid(N), Placement(
                alpha=placement[0], x_c=placement[1], z_c=placement[2]))), N),
    ]
    for name, fn, points in rows:
        seconds = _median_seconds(fn, args.repeats)
        print(f"{name:44s} {seconds * 1e3:9.3f} ms  ({seconds * 1e6 / points:7.2f} us a point)")
    print("gravity torque G(0) [N m]:", np.array2string(dynamics.gravity(np.zeros(3)),
                                                        precision=4))
    print("mass matrix M(0) [kg m^2]:")
    print(np.array2string(dynamics.mass_matrix(np.zeros(3)), precision=5))


if __name__ == "__main__":
    main()
