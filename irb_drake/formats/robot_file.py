"""The robot data file (models/irb1600_6_12.yaml): schema, checks, and its
reading into the SI :class:`~irb_drake.robot.data.RobotModel`.

The file keeps the source's numbers in the source's units (docs/method.md
§2.1-2.4); :func:`load_robot` validates them and converts to SI exactly
once. :func:`robot_file_text` writes identified friction into a copy of
such a file, every other line kept.
"""

import dataclasses
import re
from pathlib import Path
from typing import Optional

import numpy as np
import yaml
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import SpatialInertia, UnitInertia

from irb_drake.execution.dynamics_identification import DynamicsIdentification
from irb_drake.execution.identification import JOINTS, Identification, JointFit
from irb_drake.robot.collision import PAIRS
from irb_drake.robot.data import (
    COLLISION_LINKS,
    MODELS_DIR,
    POSITIONING_JOINTS,
    CollisionBox,
    Friction,
    Inertial,
    RobotModel,
)
from irb_drake.robot.kinematics import tcp_position
from irb_drake.robot.plant import PAYLOAD_BODY, make_robot
from irb_drake.robot.regressor import parameters_of, spatial_inertia
from irb_drake.robot.typed_yaml import Checker, load_checked
from irb_drake.robot.urdf import link_name, tcp_in_last_link

DEFAULT_ROBOT_FILE = MODELS_DIR / "irb1600_6_12.yaml"
#: the links whose clearances are watched: each needs a collision box
WATCHED_LINKS = tuple(link for link in COLLISION_LINKS
                      if any(link in (pair.a, pair.b) for pair in PAIRS))

_INERTIA_UNITS_TO_KG_M2 = {"kg_mm2": 1e-6, "g_mm2": 1e-9, "kg_m2": 1.0}

# ---------------------------------------------------------------- file schema


@dataclasses.dataclass
class JointData:
    name: str = ""
    theta_offset_deg: float = 0.0
    d_mm: float = 0.0
    a_mm: float = 0.0
    alpha_deg: float = 0.0
    lower_deg: float = 0.0
    upper_deg: float = 0.0
    max_speed_deg_s: float = 0.0
    torque_max_Nm: Optional[float] = None
    torque_min_Nm: Optional[float] = None


@dataclasses.dataclass
class PlanningLimitsData:
    speed_cap_rad_s: float = 0.0
    accel_bound_rad_s2: list[float] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class LinkData:
    name: str = ""
    mass_g: float = 0.0
    com_mm: list[float] = dataclasses.field(default_factory=list)
    inertia_unit: str = ""
    inertia: list[list[float]] = dataclasses.field(default_factory=list)
    # A wrist link's URDF actuator effort [N m] where its joint has no torque
    # bounds (the datasheet gives none for joints 4-6).
    effort_Nm: Optional[float] = None



@dataclasses.dataclass
class JointFrictionData:
    Fs_Nm: float = 0.0
    Fc_Nm: float = 0.0
    Fv_Nm_s_rad: float = 0.0
    ws_rad_s: float = 0.0


@dataclasses.dataclass
class LowVelocityPenaltyData:
    speed_rad_s: float = 0.0
    torque_Nm: list[float] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class FrictionData:
    joints: list[JointFrictionData] = dataclasses.field(default_factory=list)
    smoothing_rad_s: float = 0.0
    low_velocity_penalty: LowVelocityPenaltyData = dataclasses.field(
        default_factory=LowVelocityPenaltyData)


@dataclasses.dataclass
class PayloadData:
    mass_kg: float = 0.0
    com_mm: list[float] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class PlinthData:
    height_mm: float = 0.0
    width_mm: float = 0.0
    front_clearance_mm: float = 0.0


@dataclasses.dataclass
class CollisionBoxData:
    link: str = ""
    min_mm: list[float] = dataclasses.field(default_factory=list)
    max_mm: list[float] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class CollisionData:
    link_origins_mm: list[list[float]] = dataclasses.field(default_factory=list)
    boxes: list[CollisionBoxData] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class VisualData:
    link_radius_mm: list[float] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class RobotData:
    name: str = ""
    # What of this file is an assumption rather than data about the robot,
    # one line each: every result made with the file repeats them.
    assumed: list[str] = dataclasses.field(default_factory=list)
    gravity_m_s2: float = 0.0
    joints: list[JointData] = dataclasses.field(default_factory=list)
    planning_limits: PlanningLimitsData = dataclasses.field(
        default_factory=PlanningLimitsData)
    links: list[LinkData] = dataclasses.field(default_factory=list)
    wrist_placeholders: list[LinkData] = dataclasses.field(default_factory=list)
    friction: FrictionData = dataclasses.field(default_factory=FrictionData)
    payload: PayloadData = dataclasses.field(default_factory=PayloadData)
    plinth: PlinthData = dataclasses.field(default_factory=PlinthData)
    collision: CollisionData = dataclasses.field(default_factory=CollisionData)
    visual: VisualData = dataclasses.field(default_factory=VisualData)


# -------------------------------------------------------------------- loading


def load_robot(filename: "str | Path" = DEFAULT_ROBOT_FILE) -> RobotModel:
    """Reads, validates and converts a robot data file to a :class:`RobotModel`.

    Raises:
        ConfigError: one line naming the file and field, for any missing,
            mistyped or physically invalid entry.
    """
    model = _to_si(load_checked(RobotData, filename, _validate))
    _check_kinematics(model, Checker(filename))
    return model


# The closed-form kinematics (robot/kinematics.py) assume the IRB 1600's
# structure (parallel axes 2 and 3, a spherical wrist); a DH table outside it
# would be planned with the wrong geometry. At these poses the closed form
# must put the TCP where the plant built from the same table does.
KINEMATICS_POSES = 8
KINEMATICS_SEED = 0
KINEMATICS_TOLERANCE = 5e-6   # [m]


def _check_kinematics(model: RobotModel, check: Checker) -> None:
    """Refuses a DH table whose plant and closed-form FK disagree (naming
    the worst pose), at KINEMATICS_POSES poses drawn within the joint ranges."""
    robot = make_robot(model)
    plant = robot.plant
    context = plant.CreateDefaultContext()
    n = model.num_positioning_joints
    rng = np.random.default_rng(KINEMATICS_SEED)
    for _ in range(KINEMATICS_POSES):
        q = rng.uniform(model.q_lower[:n], model.q_upper[:n])
        plant.SetPositions(context, q)
        gap = np.linalg.norm(robot.tcp.CalcPoseInWorld(context).translation()
                             - tcp_position(model, q))
        if gap > KINEMATICS_TOLERANCE:
            check.fail("joints", f"the DH table is not of the arm the closed-form kinematics "
                       f"solve (parallel axes 2 and 3, a spherical wrist): at q = "
                       f"{np.degrees(q).round(1).tolist()} deg the TCP is {gap * 1e3:.3f} mm "
                       f"from the plant's")


def _validate(data: RobotData, check: Checker) -> None:
    check.positive("gravity_m_s2", data.gravity_m_s2)
    check.length("joints", data.joints, len(COLLISION_LINKS) - 1)
    n = POSITIONING_JOINTS
    six = len(data.links) == len(data.joints)
    if not six:
        check.length("links", data.links, n)
    for i, j in enumerate(data.joints):
        f = f"joints[{i}]"
        for name in ("theta_offset_deg", "d_mm", "a_mm", "alpha_deg"):
            check.finite(f"{f}.{name}", getattr(j, name))
        check.ordered(f"{f}.lower_deg", j.lower_deg, f"{f}.upper_deg", j.upper_deg)
        check.positive(f"{f}.max_speed_deg_s", j.max_speed_deg_s)
        has_torque = j.torque_max_Nm is not None and j.torque_min_Nm is not None
        if i < n and not has_torque:
            check.fail(f"{f}.torque_max_Nm", "positioning joints need torque bounds")
        if has_torque:
            check.ordered(f"{f}.torque_min_Nm", j.torque_min_Nm,
                          f"{f}.torque_max_Nm", j.torque_max_Nm)
            if not j.torque_min_Nm < 0 < j.torque_max_Nm:
                check.fail(f"{f}.torque_max_Nm", "bounds must bracket 0")
    wrist_bounds = [j.torque_max_Nm is not None for j in data.joints[n:]]
    if any(wrist_bounds) and not all(wrist_bounds):
        check.fail(f"joints[{n + wrist_bounds.index(False)}].torque_max_Nm",
                   "give the torque bounds of all three wrist joints or of none")
    p = data.planning_limits
    check.positive("planning_limits.speed_cap_rad_s", p.speed_cap_rad_s)
    if len(p.accel_bound_rad_s2) != len(data.joints):
        check.length("planning_limits.accel_bound_rad_s2", p.accel_bound_rad_s2, n)
    for i, a in enumerate(p.accel_bound_rad_s2):
        check.positive(f"planning_limits.accel_bound_rad_s2[{i}]", a)
    if six and data.wrist_placeholders:
        check.fail("wrist_placeholders", "a file with six links has no placeholders")
    if not six:
        check.length("wrist_placeholders", data.wrist_placeholders, len(data.joints) - n)
    for group, items in (("links", data.links),
                         ("wrist_placeholders", data.wrist_placeholders)):
        for i, link in enumerate(items):
            _validate_link(link, f"{group}[{i}]", check)
    for field, link, joint in _wrist(data):
        if joint.torque_max_Nm is None and link.effort_Nm is None:
            check.fail(f"{field}.effort_Nm", "a wrist link needs its joint's torque bounds "
                                             "or an effort")
        if link.effort_Nm is not None:
            check.positive(f"{field}.effort_Nm", link.effort_Nm)
    fr = data.friction
    if len(fr.joints) != len(data.joints):
        check.length("friction.joints", fr.joints, n)
    check_joint_friction(check, "friction.joints", fr.joints)
    check.positive("friction.smoothing_rad_s", fr.smoothing_rad_s)
    lv = fr.low_velocity_penalty
    check.positive("friction.low_velocity_penalty.speed_rad_s", lv.speed_rad_s)
    check.length("friction.low_velocity_penalty.torque_Nm", lv.torque_Nm, n)
    for i, t in enumerate(lv.torque_Nm):
        check.non_negative(f"friction.low_velocity_penalty.torque_Nm[{i}]", t)
    check.non_negative("payload.mass_kg", data.payload.mass_kg)
    check.vector("payload.com_mm", data.payload.com_mm, 3)
    check.positive("plinth.height_mm", data.plinth.height_mm)
    check.positive("plinth.width_mm", data.plinth.width_mm)
    check.non_negative("plinth.front_clearance_mm", data.plinth.front_clearance_mm)
    col = data.collision
    check.length("collision.link_origins_mm", col.link_origins_mm, len(COLLISION_LINKS))
    for i, origin in enumerate(col.link_origins_mm):
        check.length(f"collision.link_origins_mm[{i}]", origin, 3)
        check.finite(f"collision.link_origins_mm[{i}]", origin)
    boxed = {box.link for box in col.boxes}
    for link in WATCHED_LINKS:
        if link not in boxed:
            check.fail("collision.boxes", f"no box for {link}: its clearances (robot/"
                       f"collision.py's pairs) could not be checked")
    for i, box in enumerate(col.boxes):
        f = f"collision.boxes[{i}]"
        check.one_of(f"{f}.link", box.link, COLLISION_LINKS)
        check.length(f"{f}.min_mm", box.min_mm, 3)
        check.length(f"{f}.max_mm", box.max_mm, 3)
        for k in range(3):
            check.ordered(f"{f}.min_mm[{k}]", box.min_mm[k], f"{f}.max_mm[{k}]", box.max_mm[k])
    check.length("visual.link_radius_mm", data.visual.link_radius_mm, 6)
    for i, r in enumerate(data.visual.link_radius_mm):
        check.positive(f"visual.link_radius_mm[{i}]", r)


def _wrist(data: RobotData) -> list[tuple[str, LinkData, JointData]]:
    """(field, link, joint) of each wrist link 4-6: the file's own links or
    its placeholders."""
    n = POSITIONING_JOINTS
    if len(data.links) > n:
        return [(f"links[{i}]", data.links[i], data.joints[i])
                for i in range(n, len(data.links))]
    return [(f"wrist_placeholders[{i}]", link, data.joints[n + i])
            for i, link in enumerate(data.wrist_placeholders)]


def _effort(link: LinkData, joint: JointData) -> float:
    """A wrist joint's URDF effort [N m]: the larger of its joint's torque
    bounds where the file gives them, else its link's ``effort_Nm``."""
    if joint.torque_max_Nm is not None:
        return max(abs(joint.torque_max_Nm), abs(joint.torque_min_Nm))
    return float(link.effort_Nm)


def check_joint_friction(check: Checker, field: str, joints: list[JointFrictionData]) -> None:
    """Fs, Fc, Fv >= 0 and ws > 0 in each row ``field[i]`` of joint friction."""
    for i, jf in enumerate(joints):
        f = f"{field}[{i}]"
        check.non_negative(f"{f}.Fs_Nm", jf.Fs_Nm)
        check.non_negative(f"{f}.Fc_Nm", jf.Fc_Nm)
        check.non_negative(f"{f}.Fv_Nm_s_rad", jf.Fv_Nm_s_rad)
        check.positive(f"{f}.ws_rad_s", jf.ws_rad_s)


def joint_friction(joints: list[JointFrictionData]) -> dict:
    """Friction's Fs, Fc, Fv, ws (arrays over the joints, SI) from rows of
    joint friction."""
    return {"Fs": np.array([j.Fs_Nm for j in joints]), "Fc": np.array([j.Fc_Nm for j in joints]),
            "Fv": np.array([j.Fv_Nm_s_rad for j in joints]),
            "ws": np.array([j.ws_rad_s for j in joints])}


def _validate_link(link: LinkData, f: str, check: Checker) -> None:
    check.positive(f"{f}.mass_g", link.mass_g)
    check.length(f"{f}.com_mm", link.com_mm, 3)
    check.finite(f"{f}.com_mm", link.com_mm)
    check.one_of(f"{f}.inertia_unit", link.inertia_unit, sorted(_INERTIA_UNITS_TO_KG_M2))
    check.inertia(f"{f}.inertia", link.inertia)


def _inertial(link: LinkData) -> Inertial:
    return Inertial(
        name=link.name,
        mass=link.mass_g * 1e-3,
        com=np.array(link.com_mm) * 1e-3,
        inertia=np.array(link.inertia) * _INERTIA_UNITS_TO_KG_M2[link.inertia_unit])


def _to_si(data: RobotData) -> RobotModel:
    joints = data.joints
    n = POSITIONING_JOINTS
    wrist = _wrist(data)
    # The joints with torque bounds: 1-3, and the wrist's where the file gives them.
    bounded = joints if joints[-1].torque_max_Nm is not None else joints[:n]
    fr = data.friction
    deg = np.deg2rad

    def col(name, scale=1.0):
        return np.array([getattr(j, name) for j in joints]) * scale

    return RobotModel(
        name=data.name,
        gravity=data.gravity_m_s2,
        joint_names=tuple(j.name for j in joints),
        dh_d=col("d_mm", 1e-3),
        dh_a=col("a_mm", 1e-3),
        dh_alpha=deg(col("alpha_deg")),
        dh_theta_offset=deg(col("theta_offset_deg")),
        q_lower=deg(col("lower_deg")),
        q_upper=deg(col("upper_deg")),
        v_max=deg(col("max_speed_deg_s")),
        torque_max=np.array([j.torque_max_Nm for j in bounded]),
        torque_min=np.array([j.torque_min_Nm for j in bounded]),
        speed_cap=data.planning_limits.speed_cap_rad_s,
        accel_bound=np.array(data.planning_limits.accel_bound_rad_s2),
        links=tuple(_inertial(link) for link in data.links[:n]),
        wrist_links=tuple(_inertial(link) for _, link, _ in wrist),
        wrist_effort=np.array([_effort(link, joint) for _, link, joint in wrist]),
        wrist_assumed=bool(data.wrist_placeholders),
        assumed=tuple(data.assumed),
        friction=Friction(
            **joint_friction(fr.joints),
            smoothing=fr.smoothing_rad_s,
            penalty_speed=fr.low_velocity_penalty.speed_rad_s,
            penalty_torque=np.array(fr.low_velocity_penalty.torque_Nm)),
        payload_mass=data.payload.mass_kg,
        payload_com=np.array(data.payload.com_mm) * 1e-3,
        plinth_height=data.plinth.height_mm * 1e-3,
        plinth_width=data.plinth.width_mm * 1e-3,
        plinth_front_clearance=data.plinth.front_clearance_mm * 1e-3,
        collision_boxes=tuple(
            CollisionBox(link=COLLISION_LINKS.index(b.link),
                         origin=np.array(data.collision.link_origins_mm[
                             COLLISION_LINKS.index(b.link)]) * 1e-3,
                         lower=np.array(b.min_mm) * 1e-3, upper=np.array(b.max_mm) * 1e-3)
            for b in data.collision.boxes),
        link_radius=np.array(data.visual.link_radius_mm) * 1e-3,
    )


# ------------------------------------------------- identified friction

#: the first line of every robot file :func:`robot_file_text` writes: only
#: such a file is ever replaced by a later identification
HEADER = "# Written by irb_drake scripts/identify_friction.py"
HEADER_LINES = 2
# The friction block's joint lines of a data file written like the shipped
# one: "friction:", "  joints:", then one flow mapping per joint (comment
# lines between them are replaced with them; a comment after the last one
# belongs to what follows and stays).
_JOINT_LINES = re.compile(r"(^friction:[ \t]*\n(?:[ \t]*#.*\n)*[ \t]+joints:[ \t]*\n)"
                          r"((?:[ \t]+- \{[^\n]*\}[ \t]*(?:#[^\n]*)?\n"
                          r"|[ \t]+#[^\n]*\n(?=(?:[ \t]+#[^\n]*\n)*[ \t]+- \{))+)",
                          re.M)
# The comment paragraph above "friction:" that says what its values are: the
# data file's assumptions, or an earlier identification's logs. An
# identification replaces it with the logs it was made from.
_PROVENANCE = re.compile(r"^# (?:ASSUMPTIONS:|IDENTIFIED by scripts/identify_friction\.py)"
                         r".*\n(?:#.*\n)*?(?=friction:)", re.M)


# The shipped file's assumption an identification of joints 1-3 replaces.
FRICTION_ASSUMED = "friction of joints 1-3"


def friction_row(Fs: float, Fc: float, Fv: float, ws: float) -> dict:
    """One joint's friction (SI) as the robot file writes it: JointFrictionData's fields."""
    return dataclasses.asdict(JointFrictionData(Fs_Nm=float(Fs), Fc_Nm=float(Fc),
                                                Fv_Nm_s_rad=float(Fv), ws_rad_s=float(ws)))


def fit_row(fit: JointFit) -> dict:
    """One joint's fit as the robot file writes it."""
    return friction_row(fit.Fs, fit.Fc, fit.Fv, fit.ws)


def _joint_line(fit: JointFit, indent: str) -> str:
    fields = ", ".join(f"{name}: {value:.6g}" for name, value in fit_row(fit).items())
    return f"{indent}- {{{fields}}}\n"


def robot_file_text(base: Path, identification: Identification, logs: list[str]) -> str:
    """The data file ``base`` with its friction joints replaced by the
    symmetric fits: its comments kept where the block is written like the
    shipped file's, else the whole file re-written by the YAML dumper."""
    text = base.read_text()
    if text.startswith(HEADER):      # an earlier identification's: its header goes
        text = text.split("\n", HEADER_LINES)[HEADER_LINES]
    header = (f"{HEADER} from {len(logs)} log(s): {', '.join(logs)}\n"
              f"# (friction.joints identified; everything else copied from "
              f"{Path(base).resolve()})\n")
    names = ", ".join(logs)
    text = _PROVENANCE.sub(f"# IDENTIFIED by scripts/identify_friction.py from {names}: the "
                            f"values\n# below are of those logs' robot, not assumptions.\n",
                            text, count=1)
    text = re.sub(rf'^[ \t]+- "{FRICTION_ASSUMED}.*\n', "", text, flags=re.M)
    match = _JOINT_LINES.search(text)
    if match and len([line for line in match.group(2).splitlines()
                      if line.strip().startswith("-")]) == JOINTS:
        indent = re.match(r"[ \t]*", match.group(2)).group(0)
        lines = (f"{indent}# identified from the logs named at the top of this file\n"
                 + "".join(_joint_line(f, indent) for f in identification.symmetric))
        return header + text[:match.start(2)] + lines + text[match.end(2):]
    raw = yaml.safe_load(text)
    # A file with wrist friction keeps it: only joints 1-3 are identified here.
    raw["friction"]["joints"][:JOINTS] = [fit_row(f) for f in identification.symmetric]
    raw["assumed"] = [a for a in raw.get("assumed", []) if not a.startswith(FRICTION_ASSUMED)]
    return header + yaml.safe_dump(raw, sort_keys=False)


# ------------------------------------------------- identified dynamics

DYNAMICS_HEADER = "# Written by irb-drake identify-dynamics"


def _link_record(name: str, M, alpha: float, effort: Optional[float]) -> dict:
    """A LinkData record of spatial inertia M (about the link frame L_i's
    origin, in its axes) in the file's reading: from joint i, DH frame i axes."""
    R = RotationMatrix.MakeXRotation(alpha).inverse()
    com = R @ M.get_com()
    central = M.Shift(M.get_com()).CalcRotationalInertia().ReExpress(R).CopyToFullMatrix3()
    record = {"name": name, "mass_g": float(M.get_mass() * 1e3),
              "com_mm": [float(c * 1e3) for c in com], "inertia_unit": "kg_mm2",
              "inertia": [[float(v * 1e6) for v in row] for row in central]}
    if effort is not None:
        record["effort_Nm"] = float(effort)
    return record


def identified_robot_text(base: Path, prior: RobotModel, identification: DynamicsIdentification,
                          logs: list[str], assumed: list[str]) -> str:
    """The robot file ``base`` with the identified dynamics: six links,
    friction of six joints (Coulomb and viscous identified, the Stribeck
    excess and velocity kept from ``prior``), the tool as the payload (a
    point mass at its centre of mass: its own rotational inertia is carried
    by link 6, which moves with it, so the file's dynamics are the
    estimate's), and ``assumed`` what the logs left to the prior."""
    raw = yaml.safe_load(Path(base).read_text())
    bodies = {b.name: spatial_inertia(identification.body(b.name))
              for b in identification.bodies}
    if PAYLOAD_BODY in bodies:
        tool = bodies[PAYLOAD_BODY]
        X = tcp_in_last_link(prior, len(prior.dh_d))   # the flange in L_6
        point = SpatialInertia(tool.get_mass(), tool.get_com(),
                               UnitInertia.PointMass(tool.get_com()))

        def in_last(M):
            return parameters_of(M.ReExpress(X.rotation()).Shift(-X.translation()))
        # Link 6 takes the tool's rotational inertia about its centre of mass.
        last = link_name(len(prior.dh_d))
        bodies[last] = spatial_inertia(parameters_of(bodies[last]) + in_last(tool)
                                       - in_last(point))
    links = []
    for i in range(1, len(prior.dh_d) + 1):
        joint = raw["joints"][i - 1]
        effort = (None if joint.get("torque_max_Nm") is not None
                  else float(prior.wrist_effort[i - 1 - POSITIONING_JOINTS]))
        links.append(_link_record(link_name(i), bodies[link_name(i)], prior.dh_alpha[i - 1],
                                  effort))
    raw["links"] = links
    raw["wrist_placeholders"] = []
    fr = prior.friction.over(len(prior.dh_d))
    raw["friction"]["joints"] = [
        friction_row(Fc + (fr.Fs[j] - fr.Fc[j]), Fc, Fv, fr.ws[j])
        for j, (Fc, Fv) in enumerate(zip(identification.Fc, identification.Fv))]
    if PAYLOAD_BODY in bodies:
        tool = bodies[PAYLOAD_BODY]
        raw["payload"] = {"mass_kg": float(tool.get_mass()),
                          "com_mm": [float(c * 1e3) for c in tool.get_com()]}
    raw["assumed"] = list(assumed)
    header = (f"{DYNAMICS_HEADER} from {len(logs)} log(s): {', '.join(logs)}\n"
              f"# (links 1-6, friction of joints 1-6 and the tool identified; everything "
              f"else copied from {Path(base).resolve()})\n")
    return header + yaml.safe_dump(raw, sort_keys=False, width=100)
