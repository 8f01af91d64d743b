"""What a plan reports: result.yaml (formats/result_file.py), trajectory.csv
and plots, each written atomically.

Units at this edge: angles of the placement in degrees, lengths in m,
energies in J, times in s; the trajectory table is SI (rad, rad/s, N m, W).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from irb_drake.formats.result_file import RESULT_FILE, result_text  # noqa: E402
from irb_drake.output.files import ResultFolder, table_text  # noqa: E402
from irb_drake.planning.problem.constraints import UNITS, active_constraints  # noqa: E402
from irb_drake.planning.problem.energy import power  # noqa: E402
from irb_drake.planning.optimiser.evaluation import Plan  # noqa: E402
from irb_drake.planning.problem.arm_path import joint_path_of  # noqa: E402
from irb_drake.planning.problem.placement import Placement  # noqa: E402
from irb_drake.planning.problem.profiles import sample, time_law  # noqa: E402
from irb_drake.planning.problem.task import Task  # noqa: E402
from irb_drake.robot.kinematics import dh_frames  # noqa: E402

PLOTS = ("path_3d.png", "joints.png", "torque.png", "power.png")
# Corner pairs of a box's 12 edges (corners indexed by their sign bits x, y, z).
BOX_EDGES = [(i, j) for i in range(8) for j in range(i + 1, 8)
              if bin(i ^ j).count("1") == 1]


def trajectory_table(plan: Plan) -> tuple[list[str], np.ndarray]:
    """Header and rows of trajectory.csv (dense grid, SI)."""
    tr = plan.trajectory
    n = tr.q.shape[1]
    header = ["t_s", "theta_rad"]
    columns = [tr.t[:, None], tr.theta[:, None]]
    for name, unit, values in (("q", "rad", tr.q), ("q_dot", "rad_s", tr.q_dot),
                               ("q_ddot", "rad_s2", tr.q_ddot), ("q_dddot", "rad_s3", tr.q_dddot),
                               ("tau", "Nm", tr.tau), ("power", "W", tr.p_joint)):
        header += [f"{name}{j + 1}_{unit}" for j in range(n)]
        columns.append(values)
    return header, np.hstack(columns)


def label_joint_grid(axes: np.ndarray, row_labels: list[str]) -> None:
    """Titles a grid of axes (a row per quantity, a column per joint, time
    along x): joint numbers on top, the quantity at the left, t at the bottom."""
    for j, ax in enumerate(axes[0]):
        ax.set_title(f"joint {j + 1}")
    for label, ax in zip(row_labels, axes[:, 0]):
        ax.set_ylabel(label)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")


def write_results(plan: Plan, folder: ResultFolder) -> None:
    """result.yaml, trajectory.csv and the plots into ``folder``: one set,
    replacing the earlier one whole (files.py)."""
    with folder.replacing():
        folder.write_text(RESULT_FILE, result_text(plan))
        folder.write_text("trajectory.csv", table_text(*trajectory_table(plan)))
        for name, plot in zip(PLOTS, (_plot_path, _plot_joints, _plot_torque, _plot_power)):
            folder.write_with(name, lambda path, plot=plot: plot(plan, path))


# -------------------------------------------------------------------- plots


def _plot_path(plan: Plan, filename: Path) -> None:
    model, tr = plan.task.robot, plan.trajectory
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    loop = np.vstack([tr.tcp, tr.tcp[:1]])
    ax.plot(*loop.T, color="tab:red", lw=2, label="TCP path")
    arm = np.array([X[:3, 3] for X in dh_frames(model, tr.q[0])])
    ax.plot(*arm.T, "-o", color="tab:orange", lw=4, label="arm at theta = 0")
    h = model.plinth_height
    task = plan.task
    # The arm's boxes (planning/problem/arm.py: its collision geometry at theta = 0,
    # or the six-axis cell at the plan's placement); the tool from the flange
    # to the TCP (a point for a TCP at the flange) and its radius about the TCP.
    boxes, label = task.arm.drawn_boxes(task, plan.placement, tr.q[0]), task.arm.boxes_label
    ax.plot(*np.array([arm[-1], tr.tcp[0]]).T, color="tab:red", lw=3, label="tool")
    u = np.linspace(0, 2 * np.pi, 40)
    radius = task.arm.tool_radius
    ax.plot(tr.tcp[0, 0] + radius * np.cos(u), tr.tcp[0, 1] + radius * np.sin(u),
            np.full_like(u, tr.tcp[0, 2]), color="tab:red", lw=0.8, label="tool radius")
    for k, corners in enumerate(boxes):
        for i, j in BOX_EDGES:
            ax.plot(*corners[[i, j]].T, color="grey", lw=0.7,
                    label=label if k == 0 and i == 0 and j == 1 else None)
    ax.plot([0, 0], [0, 0], [0, model.dh_d[0]], color="black", lw=2, label="joint 1 axis")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_box_aspect((1, 1, 1))
    lim = 1.1
    ax.set_xlim(-0.3, lim)
    ax.set_ylim(-0.7, 0.7)
    ax.set_zlim(-h, lim + 0.2)
    ax.legend(loc="upper left")
    ax.set_title(f"{plan.task.name}: path, arm and its collision geometry")
    fig.savefig(filename, dpi=110)
    plt.close(fig)


def _limit_lines(ax, lower, upper, color):
    for bound in (lower, upper):
        if np.isfinite(bound):
            ax.axhline(bound, color=color, ls="--", lw=0.8)


def joints_figure(plan: Plan):
    """q, q_dot, q_ddot, jerk of each joint against t, with every limit dashed."""
    task, tr = plan.task, plan.trajectory
    bounds = {c.name: c.bounds(1) for c in active_constraints(task)}
    n = tr.q.shape[1]
    rows = (("q [rad]", tr.q, "joint_range"), ("q_dot [rad/s]", tr.q_dot, "joint_speed"),
            ("q_ddot [rad/s^2]", tr.q_ddot, "joint_acceleration"),
            ("jerk [rad/s^3]", tr.q_dddot, "joint_jerk"))
    fig, axes = plt.subplots(len(rows), n, figsize=(12, 10), sharex=True)
    for r, (_, values, name) in enumerate(rows):
        for j in range(n):
            ax = axes[r, j]
            ax.plot(tr.t, values[:, j], color=f"C{j}")
            if name in bounds and j < len(bounds[name].lower):   # a bounded joint
                _limit_lines(ax, bounds[name].lower[j], bounds[name].upper[j], "red")
    label_joint_grid(axes, [row[0] for row in rows])
    fig.suptitle(f"{task.name}: joint motion (dashed: limits)")
    fig.tight_layout()
    return fig


def torque_figure(plan: Plan):
    """The torque of each joint against t, with its bounds dashed."""
    model, tr = plan.task.robot, plan.trajectory
    n = tr.tau.shape[1]
    fig, axes = plt.subplots(1, n, figsize=(12, 3.5), sharex=True)
    for j in range(n):
        axes[j].plot(tr.t, tr.tau[:, j], color=f"C{j}")
        if j < len(model.torque_min):   # the wrist has no torque data
            _limit_lines(axes[j], model.torque_min[j], model.torque_max[j], "red")
        axes[j].set_title(f"joint {j + 1} torque [N m]")
        axes[j].set_xlabel("t [s]")
    fig.suptitle(f"{plan.task.name}: joint torques (dashed: the torque bounds)")
    fig.tight_layout()
    return fig


def _save(fig, filename: Path) -> None:
    fig.savefig(filename, dpi=100)
    plt.close(fig)


def _plot_joints(plan: Plan, filename: Path) -> None:
    _save(joints_figure(plan), filename)


def _plot_torque(plan: Plan, filename: Path) -> None:
    _save(torque_figure(plan), filename)


def _plot_power(plan: Plan, filename: Path) -> None:
    tr = plan.trajectory
    P = power(tr.p_joint, plan.task.power)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for j in range(tr.p_joint.shape[1]):
        ax1.plot(tr.t, tr.p_joint[:, j], label=f"tau{j + 1} q_dot{j + 1}")
    ax1.plot(tr.t, P, color="black", lw=2, label=f"P ({plan.task.power.name})")
    ax1.set_ylabel("power [W]")
    ax1.legend(fontsize=8)
    ax2.plot(tr.t, np.concatenate([[0.0], np.cumsum(P * tr.dt())[:-1]]), color="black")
    ax2.set_ylabel("cumulative energy [J]")
    ax2.set_xlabel("t [s]")
    fig.suptitle(f"{plan.task.name}: power and energy, E = {plan.energy:.2f} J per lap")
    fig.tight_layout()
    fig.savefig(filename, dpi=100)
    plt.close(fig)


# ------------------------------------------------------------------ console


def summary(plan: Plan) -> str:
    """The final table of a plan (placement, profile, energies, checks)."""
    p = plan.placement
    worst = max(plan.checks.items(), key=lambda kv: kv[1].max_violation)
    lines = [
        f"task               {plan.task.name}  ({plan.task.power.name})",
        f"placement          alpha {np.degrees(p.alpha):7.3f} deg  beta "
        f"{np.degrees(p.beta):7.3f} deg  gamma {np.degrees(p.gamma):7.3f} deg  centre "
        f"({p.x_c:.4f}, {p.y_c:.4f}, {p.z_c:.4f}) m"
        + (f"  tool spin {np.degrees(p.spin):7.3f} deg" if plan.task.arm.spins_tool else ""),
        "coefficients       " + ", ".join(f"{a:.5f}" for a in plan.coefficients),
        f"lap time           {plan.lap_time:.4f} s",
        f"energy (true)      {plan.energy:.3f} J per lap   per joint "
        + ", ".join(f"{e:.3f}" for e in plan.energy_per_joint) + " J",
        f"energy (penalised) {plan.energy_penalised:.3f} J",
        *([f"optimised with     {plan.task.optimiser_friction.value} friction; delivered: "
           f"{plan.delivered.value.replace('_', ' ')}", _best_constant_line(plan)]
          if plan.delivered else []),
        f"constant speed     {plan.energy_constant_speed:.3f} J at the same placement and "
        f"lap time "
        f"({100 * (1 - plan.energy / plan.energy_constant_speed):.2f} % saved; "
        + (f"it breaks {', '.join(plan.constant_speed_violates)})"
           if plan.constant_speed_violates else "it is feasible too)"),
        f"dense-grid check   {'feasible' if plan.feasible else 'INFEASIBLE'}; largest "
        f"violation {worst[1].max_violation:.2e} {UNITS[worst[0]]} ({worst[0]}"
        f"{': ' + worst[1].detail if worst[1].detail else ''})",
        f"closest approach   {plan.checks['collision'].detail} (clearance asked: "
        f"{plan.task.clearance * 1e3:g} mm)",
    ]
    if plan.starts:
        ok = sum(r.success for r in plan.starts)
        lines.append(f"starts             {ok}/{len(plan.starts)} succeeded, best start "
                     f"{plan.best_start + 1}")
        lines.append(f"search time        {plan.search_time:.3f} s (screening, local solves, "
                     f"refinement, dense check, true energy)")
    return "\n".join(lines)


def _best_constant_line(plan: Plan) -> str:
    """The best constant-speed lap across the window at the plan's placement."""
    best = plan.best_constant_speed
    if best is None:
        return ("best constant      none across the lap window keeps every limit at this "
                "placement")
    return (f"best constant      {best.energy:.3f} J at {best.lap_time:.3f} s, the least of "
            f"the window's constant-speed laps that keep every limit (the plan saves "
            f"{100 * (1 - plan.energy / best.energy):.2f} %)")


def joint_table(task: Task, placement: Placement, a: np.ndarray, period: float
                ) -> tuple[list[str], np.ndarray]:
    """The optimised lap per controller sample: t [s], theta [rad], and each
    of the arm's six axes' angle and speed, in degrees (an ABB joint
    target's unit) and in radians. A planning3 plan moves joints 1-3 and
    holds the wrist, joints 4-6, at 0 as its model does; an arm6 plan moves
    all six.

    theta(t) inverts t(theta) = integral d theta / h, tabulated on a fine grid
    (the task's report grid) and interpolated at t_k = k * period.
    """
    theta_fine, t_fine = time_law(task.profile, a, task.solver.report_grid_points)
    t = np.arange(0.0, t_fine[-1], period)
    theta = np.interp(t, t_fine, theta_fine)
    path = joint_path_of(task, placement, theta)
    h = sample(task.profile.basis(theta), a).h
    axes = len(task.robot.dh_d)
    q = np.zeros((len(t), axes))
    q_dot = np.zeros((len(t), axes))
    n = path.q.shape[1]
    q[:, :n], q_dot[:, :n] = path.q, path.dq * h[:, None]
    joints = range(1, axes + 1)
    header = (["t_s", "theta_rad"] + [f"q{j}_deg" for j in joints] + [f"q{j}_rad" for j in joints]
              + [f"q_dot{j}_deg_s" for j in joints] + [f"q_dot{j}_rad_s" for j in joints])
    return header, np.hstack([t[:, None], theta[:, None], np.degrees(q), q,
                              np.degrees(q_dot), q_dot])
