"""Times the dynamics: one float and one AutoDiffXd inverse-dynamics call,
and the path-dynamics coefficients of a 200-point path (float and AutoDiffXd
with 3 derivatives, the planner's placement variables); prints the medians
and the numbers the foundation issue asks for.

    python scripts/bench_dynamics.py [--repeats N]
"""

import argparse
import statistics
import time

import numpy as np
from pydrake.autodiffutils import InitializeAutoDiff

from irb_drake.robot.data import load_robot
from irb_drake.robot.dynamics import Dynamics
from irb_drake.robot.plant import make_robot


def _median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    model = load_robot()
    dynamics = Dynamics(make_robot(model))
    q, v, a = np.array([0.1, 0.2, -0.3]), np.array([0.3, -0.2, 0.5]), np.array([0.1, 0.2, 0.3])
    q_ad = InitializeAutoDiff(q).ravel()
    s = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    path = np.stack([0.3 * np.sin(s), 0.2 * np.cos(s), 0.1 * np.sin(2 * s)], axis=1)
    dpath = np.stack([0.3 * np.cos(s), -0.2 * np.sin(s), 0.2 * np.cos(2 * s)], axis=1)
    ddpath = np.stack([-0.3 * np.sin(s), -0.2 * np.cos(s), -0.4 * np.sin(2 * s)], axis=1)
    # AutoDiffXd path with 3 derivatives, as for the placement (alpha, x_c, z_c).
    seed = InitializeAutoDiff(np.zeros(3)).ravel()
    path_ad = path + seed[None, :]
    dpath_ad, ddpath_ad = dpath + 0 * seed[None, :], ddpath + 0 * seed[None, :]

    rows = [
        ("inverse dynamics, float", _median_seconds(
            lambda: dynamics.inverse_dynamics(q, v, a), args.repeats)),
        ("inverse dynamics, AutoDiffXd(3)", _median_seconds(
            lambda: dynamics.inverse_dynamics(q_ad, v, a, "smooth"), args.repeats)),
        ("path coefficients, 200 points, float", _median_seconds(
            lambda: dynamics.path_coefficients(path, dpath, ddpath), 10)),
        ("path coefficients, 200 points, AutoDiffXd(3)", _median_seconds(
            lambda: dynamics.path_coefficients(path_ad, dpath_ad, ddpath_ad), 5)),
    ]
    for name, seconds in rows:
        print(f"{name:48s} {seconds * 1e3:9.3f} ms")
    print("gravity torque G(0) [N m]:", np.array2string(dynamics.gravity(np.zeros(3)),
                                                        precision=4))
    print("mass matrix M(0) [kg m^2]:")
    print(np.array2string(dynamics.mass_matrix(np.zeros(3)), precision=5))


if __name__ == "__main__":
    main()
