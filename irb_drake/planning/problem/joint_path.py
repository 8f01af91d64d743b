"""The joint path q = phi(theta) of a TCP path, and its first three derivatives.

The closed-form IK (4.5)-(4.11) gives phi; phi', phi'', phi''' follow by
differentiating the IK relations analytically (4.13)-(4.15), so any TCP path
works.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irb_drake.planning.problem.paths import TcpJet
from irb_drake.planning.problem.placement import Placement
from irb_drake.robot import dual
from irb_drake.robot.data import RobotModel
from irb_drake.robot.kinematics import ELBOW_UP, tcp_ik


@dataclasses.dataclass(frozen=True)
class JointPath:
    """phi and its theta-derivatives at N points, each (N, n) [rad], along
    the TCP path ``tcp``; ``placement``, where known, the one it is the
    joint path of (the six-axis cell's collision model reads it)."""
    q: object
    dq: object
    ddq: object
    dddq: object
    tcp: TcpJet
    placement: Placement | None = None


def joint_path(model: RobotModel, tcp: TcpJet, branch: str = ELBOW_UP) -> JointPath:
    """phi, phi', phi'', phi''' of the simplified robot along ``tcp``.

    Cylindrical coordinates: x + i y = rho exp(i q1), differentiated three
    times, gives rho^(k) and q1^(k); in the arm plane u = rho - a1 and
    w = z - d1 satisfy u = a2 sin(b2) + d cos(b3), w = a2 cos(b2) - d sin(b3)
    with b2 = q2, b3 = q2 + q3 (see kinematics); differentiating these by
    Faa di Bruno gives a 2x2 linear system per order for (b2^(k), b3^(k)).

    Floats in, floats out; Duals in (a placement being differentiated), Duals
    out, with the derivatives carried through.

    Raises:
        UnreachableError: a path point is out of reach (names the point).
    """
    a2 = model.dh_a[1]
    d = model.dh_d[3] + model.dh_d[5]
    q = tcp_ik(model, tcp.p, branch)
    (x, y, z), (x1, y1, z1), (x2, y2, z2), (x3, y3, z3) = (
        (a[:, 0], a[:, 1], a[:, 2]) for a in (tcp.p, tcp.dp, tcp.ddp, tcp.dddp))
    # rho e^{i q1}: with e^{-i q1} (x^(k) + i y^(k)) = A_k + i B_k,
    #   A1 = rho',  B1 = rho q1',
    #   A2 = rho'' - rho q1'^2,  B2 = 2 rho' q1' + rho q1'',
    #   A3 = rho''' - 3 rho' q1'^2 - 3 rho q1' q1'',
    #   B3 = 3 rho'' q1' + 3 rho' q1'' + rho q1''' - rho q1'^3.
    c1, s1 = np.cos(q[:, 0]), np.sin(q[:, 0])
    rho = np.sqrt(x * x + y * y)
    A1, B1 = c1 * x1 + s1 * y1, c1 * y1 - s1 * x1
    A2, B2 = c1 * x2 + s1 * y2, c1 * y2 - s1 * x2
    A3, B3 = c1 * x3 + s1 * y3, c1 * y3 - s1 * x3
    rho1, dq1 = A1, B1 / rho
    rho2 = A2 + rho * dq1 ** 2
    ddq1 = (B2 - 2 * rho1 * dq1) / rho
    rho3 = A3 + 3 * rho1 * dq1 ** 2 + 3 * rho * dq1 * ddq1
    dddq1 = (B3 - 3 * rho2 * dq1 - 3 * rho1 * ddq1 + rho * dq1 ** 3) / rho
    # Arm plane, b = (b2, b3). u^(k) = a2 (sin b2)^(k) + d (cos b3)^(k),
    # w^(k) = a2 (cos b2)^(k) - d (sin b3)^(k); the b^(k) terms form
    # J b^(k) with J = [[a2 cos b2, -d sin b3], [-a2 sin b2, -d cos b3]].
    b2, b3 = q[:, 1], q[:, 1] + q[:, 2]
    cb2, sb2, cb3, sb3 = np.cos(b2), np.sin(b2), np.cos(b3), np.sin(b3)
    det = -a2 * d * (cb2 * cb3 + sb2 * sb3)  # = -a2 d cos(q3): 0 with the arm stretched

    def solve(ru, rw):  # J [db2, db3] = [ru, rw]
        db2 = (-d * cb3 * ru + d * sb3 * rw) / det
        db3 = (a2 * sb2 * ru + a2 * cb2 * rw) / det
        return db2, db3

    u1, w1 = rho1, z1
    e2, e3 = solve(u1, w1)
    # Second order: (sin b)'' = cos b b'' - sin b b'^2, (cos b)'' = -sin b b'' - cos b b'^2.
    u2 = rho2 - (-a2 * sb2 * e2 ** 2 - d * cb3 * e3 ** 2)
    w2 = z2 - (-a2 * cb2 * e2 ** 2 + d * sb3 * e3 ** 2)
    f2, f3 = solve(u2, w2)
    # Third order: (sin b)''' = cos b b''' - 3 sin b b' b'' - cos b b'^3,
    #              (cos b)''' = -sin b b''' - 3 cos b b' b'' + sin b b'^3.
    u3 = rho3 - (a2 * (-3 * sb2 * e2 * f2 - cb2 * e2 ** 3)
                 + d * (-3 * cb3 * e3 * f3 + sb3 * e3 ** 3))
    w3 = z3 - (a2 * (-3 * cb2 * e2 * f2 + sb2 * e2 ** 3)
               - d * (-3 * sb3 * e3 * f3 - cb3 * e3 ** 3))
    g2, g3 = solve(u3, w3)
    dq = dual.stack([dq1, e2, e3 - e2], axis=1)
    ddq = dual.stack([ddq1, f2, f3 - f2], axis=1)
    dddq = dual.stack([dddq1, g2, g3 - g2], axis=1)
    return JointPath(q=q, dq=dq, ddq=ddq, dddq=dddq, tcp=tcp)
