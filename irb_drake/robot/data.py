"""The robot in SI: :class:`RobotModel`, what every module reads of the arm.

The robot data file (models/irb1600_6_12.yaml) keeps the source's numbers in
the source's units (docs/method.md §2.1-2.4); formats/robot_file.py reads,
checks and converts it to SI exactly once.
"""

import dataclasses
from pathlib import Path

import numpy as np


def _models_dir() -> Path:
    """Where the robot files live.

    A wheel ships the repository's top-level models/ as ``irb_drake/models``
    (pyproject.toml maps it there); in a source checkout, editable install
    included, it is the models/ folder at the top, where a user edits it.
    """
    package = Path(__file__).resolve().parents[1]
    installed = package / "models"
    return installed if installed.is_dir() else package.parent / "models"


MODELS_DIR = _models_dir()

# ------------------------------------------------------------------ SI model


@dataclasses.dataclass(frozen=True)
class Inertial:
    """One body in the docs/method.md §2.3 reading, SI.

    ``com`` [m] is the vector from joint i (origin of DH frame i-1) to the
    c.o.m., in the axes of DH frame i; ``inertia`` [kg m^2] is about the c.o.m.
    in the axes of DH frame i.
    """
    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclasses.dataclass(frozen=True)
class Friction:
    """docs/method.md §2.4 per-joint friction parameters, SI (arrays over joints 1-3)."""
    Fs: np.ndarray          # static (breakaway) torque [N m]
    Fc: np.ndarray          # Coulomb torque [N m]
    Fv: np.ndarray          # viscous coefficient [N m s/rad]
    ws: np.ndarray          # Stribeck velocity [rad/s]
    smoothing: float        # tanh smoothing velocity [rad/s]
    penalty_speed: float    # low-velocity penalty below this speed [rad/s]
    penalty_torque: np.ndarray  # its peak torque at q_dot -> 0 [N m]

    def over(self, joints: int) -> "Friction":
        """This friction over joints 1..``joints``: the data's rows cut there,
        and joints past the data's with none (a file without wrist friction:
        a stated assumption, docs/method.md §6.4): zero torques, unit
        Stribeck velocities."""

        def fit(x, fill=0.0):
            x = np.asarray(x, float)[:joints]
            return np.concatenate([x, np.full(joints - len(x), fill)])

        return dataclasses.replace(self, Fs=fit(self.Fs), Fc=fit(self.Fc), Fv=fit(self.Fv),
                                   ws=fit(self.ws, 1.0), penalty_torque=fit(self.penalty_torque))


#: the arm's positioning joints 1-3, the three-joint planning model's: the
#: structure the closed-form kinematics solve (robot/kinematics.py), not data
POSITIONING_JOINTS = 3

COLLISION_LINKS = ("base_link", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6")


@dataclasses.dataclass(frozen=True)
class CollisionBox:
    """An axis-aligned box [m] in the frame of link ``link`` (0 = base_link) of
    the collision description; that frame is unrotated at ``origin`` at q = 0."""
    link: int
    origin: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


@dataclasses.dataclass(frozen=True)
class RobotModel:
    """The robot in SI units: what every module of irb_drake reads.

    Arrays over joints have 6 entries (all axes) but the bounds the file
    may give for the positioning joints alone (``torque_max``,
    ``torque_min``, ``accel_bound``: 3 or 6 entries, the wrist's where the
    file has them) and friction (3 or 6; :meth:`Friction.over` fits it to an
    arm). ``wrist_assumed``: links 4-6 are the data file's placeholders
    and link 3 holds the wrist's mass (the source's reading); otherwise they
    are the file's own (identified) links, and the three-joint model carries
    them on link 3 (robot/urdf.py).
    """
    name: str
    gravity: float                  # [m/s^2]
    joint_names: tuple
    dh_d: np.ndarray                # [m]
    dh_a: np.ndarray                # [m]
    dh_alpha: np.ndarray            # [rad]
    dh_theta_offset: np.ndarray     # [rad]
    q_lower: np.ndarray             # [rad]
    q_upper: np.ndarray             # [rad]
    v_max: np.ndarray               # datasheet speed [rad/s]
    torque_max: np.ndarray          # joints 1-3, or 1-6 [N m]
    torque_min: np.ndarray          # joints 1-3, or 1-6 [N m]
    speed_cap: float                # planner's |q_dot| cap [rad/s]
    accel_bound: np.ndarray         # planner's |q_ddot| bounds, joints 1-3 or 1-6 [rad/s^2]
    links: tuple                    # Inertial of links 1-3
    wrist_links: tuple              # Inertial of links 4-6 (placeholders if wrist_assumed)
    wrist_effort: np.ndarray        # URDF effort of joints 4-6 [N m]
    wrist_assumed: bool             # links 4-6 placeholders, not data
    assumed: tuple                  # what of the file is assumed, one line each
    friction: Friction
    payload_mass: float             # [kg]
    payload_com: np.ndarray         # from the flange, flange axes [m]
    plinth_height: float            # [m]
    plinth_width: float             # [m]
    plinth_front_clearance: float   # [m]
    collision_boxes: tuple          # CollisionBox
    link_radius: np.ndarray         # visual only [m]

    @property
    def num_positioning_joints(self) -> int:
        return POSITIONING_JOINTS


    @property
    def speed_limit(self) -> np.ndarray:
        """|q_dot| bound of joints 1-3 [rad/s]: the datasheet's, capped by the planner's."""
        return np.minimum(self.v_max[:self.num_positioning_joints], self.speed_cap)

    def speed_bounds(self, joints: int) -> np.ndarray:
        """|q_dot| bound of joints 1..``joints`` [rad/s]: :attr:`speed_limit`
        on the positioning joints (the cap is where their friction was
        identified); the datasheet's on the wrist's, which have no friction data."""
        return np.concatenate([self.speed_limit, self.v_max[self.num_positioning_joints:joints]])
