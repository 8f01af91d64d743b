"""An identification of the six-joint dynamics, reported: identification.yaml
(each base parameter with its standard deviation, the torque fit per joint,
the validation) and torque_fit.png (measured against predicted torque)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from irb_drake.execution.dynamics_identification import (  # noqa: E402
    JOINTS,
    DynamicsIdentification,
    IdentifyDynamicsData,
    Samples,
    moving_rms,
)


def torque_error(predicted: np.ndarray, s: Samples, settings: IdentifyDynamicsData) -> dict:
    """The RMS error of ``predicted`` torque per joint in % of each joint's
    torque range: where the joint moves (moving_rms) and over every sample."""
    residual = predicted - s.tau
    span = np.ptp(s.tau, axis=0)
    moving = np.abs(s.q_dot) >= settings.friction_min_speed_rad_s
    return {"rms_percent_of_range": (100 * moving_rms(residual, s, settings) / span).tolist(),
            "rms_percent_of_range_every_sample": (100 * np.sqrt(np.mean(
                residual ** 2, axis=0)) / span).tolist(),
            "moving_fraction": moving.mean(axis=0).tolist()}


def identification_dict(identification: DynamicsIdentification, logs: list[str],
                        robot_file: Path, validation: dict | None) -> dict:
    """The content of identification.yaml (SI)."""
    i = identification
    return {
        "logs": logs, "robot_file": str(robot_file), "samples": i.samples,
        # Over the samples where each joint moves (at rest a joint holds anything
        # within its static friction): execution/dynamics_identification.py, moving_rms.
        "torque_fit": [{"joint": j + 1, "rms_Nm": float(i.rms[j]),
                        "rms_percent_of_range": float(100 * i.rms[j] / i.torque_range[j])}
                       for j in range(JOINTS)],
        "friction": [{"joint": j + 1, "Fc_Nm": float(i.Fc[j]), "Fv_Nm_s_rad": float(i.Fv[j])}
                     for j in range(JOINTS)],
        "base_parameters": [{"formula": name, "value": float(v), "std": float(s),
                             "prior": float(p)}
                            for name, v, s, p in zip(i.base.names, i.beta, i.beta_std,
                                                     i.beta_prior)],
        "poorly_identified": list(i.poorly_identified),
        "validation": validation or "no --validate log given",
    }


def plot_fit(measured: Samples, predicted: np.ndarray, path: Path, title: str) -> None:
    """Measured and predicted torque of every joint against sample time."""
    fig, axes = plt.subplots(JOINTS, 1, figsize=(9, 11), sharex=True)
    k = np.arange(len(measured.tau))
    for j, ax in enumerate(axes):
        ax.plot(k, measured.tau[:, j], lw=0.6, label="measured")
        ax.plot(k, predicted[:, j], lw=0.6, label="identified model")
        ax.set_ylabel(f"tau{j + 1} [N m]", fontsize=8)
    axes[0].legend(fontsize=7)
    axes[0].set_title(title, fontsize=9)
    axes[-1].set_xlabel("sample")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
