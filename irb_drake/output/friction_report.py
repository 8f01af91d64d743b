"""A friction identification's report: friction_fit.yaml and friction_fit.png
(execution/identification.py); the robot file with the identified friction
is formats/robot_file.py's."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from irb_drake.execution.identification import (  # noqa: E402
    JOINTS,
    Identification,
    JointFit,
)
from irb_drake.formats.robot_file import HEADER, fit_row, friction_row  # noqa: E402
from irb_drake.output.files import OutputError  # noqa: E402
from irb_drake.robot.data import Friction  # noqa: E402
from irb_drake.robot.friction import FrictionModel, friction_torque  # noqa: E402


def check_robot_target(path: Path) -> None:
    """Raises OutputError unless ``path`` is new or a file this module wrote,
    in a folder that exists or can be made (its nearest existing ancestor a
    folder)."""
    ancestor = path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"{path}: {ancestor} is not a folder")
    if path.exists():
        first = path.read_text().splitlines()[:1] if path.is_file() else []
        if not first or not first[0].startswith(HEADER):
            raise OutputError(f"{path}: exists and was not written by identify_friction.py; "
                              f"refusing to replace it (choose another --out)")


def _fit_record(f: JointFit) -> dict:
    return {**fit_row(f), "residual_rms_Nm": f.rms, "runs": f.runs}


def fit_dict(identification: Identification, before: Friction, logs: list[str],
             robot_file: Path) -> dict:
    """The content of friction_fit.yaml (SI; N m, rad/s)."""
    per_joint = []
    for j, fit in enumerate(identification.symmetric):
        directions = {("positive" if f.direction > 0 else "negative"): _fit_record(f)
                      for f in identification.per_direction if f.joint == j}
        per_joint.append({
            "joint": j + 1, "fit": _fit_record(fit),
            "per_direction": directions or "too few runs in each direction alone",
            "data_file_before": friction_row(before.Fs[j], before.Fc[j], before.Fv[j],
                                             before.ws[j])})
    return {"logs": logs, "robot_file": str(robot_file), "joints": per_joint,
            "runs": [{"joint": r.joint + 1, "speed_rad_s": r.speed, "friction_Nm": r.friction,
                      "samples": r.samples, "log": r.log} for r in identification.runs]}


def plot_fit(identification: Identification, before: Friction, path: Path) -> None:
    """Friction against speed per joint: the runs of both directions
    (mirrored), the fit and the data file's curve before."""
    fig, axes = plt.subplots(1, JOINTS, figsize=(14, 4.2), layout="constrained")
    for j, (ax, fit) in enumerate(zip(axes, identification.symmetric)):
        runs = [r for r in identification.runs if r.joint == j]
        for sign, marker, label in ((1, "o", "runs, q_dot > 0"), (-1, "s", "runs, q_dot < 0")):
            mine = [r for r in runs if np.sign(r.speed) == sign]
            ax.plot([abs(r.speed) for r in mine], [sign * r.friction for r in mine], marker,
                    mfc="none", label=label)
        speeds = np.geomspace(min(abs(r.speed) for r in runs) / 2,
                              max(abs(r.speed) for r in runs) * 1.2, 300)
        ax.plot(speeds, fit.torque(speeds), "k-", label="fit")
        old = friction_torque(before, np.outer(speeds, np.ones(JOINTS)), FrictionModel.EXACT)[:, j]
        ax.plot(speeds, old, "k--", lw=0.8, label="data file before")
        ax.set_xscale("log")
        ax.set_title(f"joint {j + 1}: Fs {fit.Fs:.2f}, Fc {fit.Fc:.2f} N m, Fv {fit.Fv:.2f} "
                     f"N m s/rad, ws {1e3 * fit.ws:.2f} mrad/s", fontsize=8)
        ax.set_xlabel("|q_dot| [rad/s]")
        ax.set_ylabel("friction torque [N m]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Friction identified from constant-speed runs (gravity removed through the "
                 "plant)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
