"""Explicit standard-DH kinematics of an arm (Table A.1 for the thesis's), in numpy.

This is the thesis's own description of the arm (Sec. 2.3.2, Appendix A),
written independently of Drake so that the URDF and the ``MultibodyPlant`` can
be checked against it, and so that controllers and studies have a cheap,
dependency-free forward kinematics.

Convention [Niku 2001]: frame i is fixed to link i, and
``T_{i-1,i} = Rz(theta_i + q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` for a revolute
joint, ``Rz(theta_i) Tz(d_i + q_i) Tx(a_i) Rx(alpha_i)`` for the prismatic
joint 3. Joint i turns about (slides along) z_{i-1}. The end-effector is the
origin of frame 6.
"""

from __future__ import annotations

import numpy as np

from shipcrane_drake.model.parameters import NUM_JOINTS


def rot_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def homogeneous(rotation: np.ndarray, translation) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = translation
    return T


def dh_transform(alpha: float, a: float, theta: float, d: float) -> np.ndarray:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha) as a 4x4 homogeneous matrix."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


class DhKinematics:
    """Forward kinematics and geometric Jacobians from an arm's DH table.

    Args:
        arm: the arm (``model.arm.Arm``).
        a6_m: the tool length, the last DH row's a (Table A.1: 0.508 m or 0.381 m).
    """

    def __init__(self, arm, a6_m: float):
        params = arm
        self.alpha, self.a, self.theta, self.d = params.dh_arrays(a6_m)
        self.prismatic = params.is_prismatic()

    def frames(self, q) -> list[np.ndarray]:
        """Poses X_0i of DH frames 0..6 in base coordinates (7 matrices)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (NUM_JOINTS,):
            raise ValueError(f"q must have {NUM_JOINTS} entries, got shape {q.shape}")
        X = [np.eye(4)]
        for i in range(NUM_JOINTS):
            theta = self.theta[i] + (0.0 if self.prismatic[i] else q[i])
            d = self.d[i] + (q[i] if self.prismatic[i] else 0.0)
            X.append(X[-1] @ dh_transform(self.alpha[i], self.a[i], theta, d))
        return X

    def end_effector_pose(self, q) -> np.ndarray:
        """X_06: the end-effector frame in base coordinates."""
        return self.frames(q)[-1]

    def point_jacobian(self, q, link: int, p_link) -> np.ndarray:
        """3x6 Jacobian of a point fixed in DH frame ``link`` (1..6).

        Columns j >= link are zero. Revolute joint j: z_{j-1} x (p - o_{j-1});
        prismatic: z_{j-1}.
        """
        X = self.frames(q)
        p = X[link][:3, :3] @ np.asarray(p_link, dtype=float) + X[link][:3, 3]
        J = np.zeros((3, NUM_JOINTS))
        for j in range(link):
            z, o = X[j][:3, 2], X[j][:3, 3]
            J[:, j] = z if self.prismatic[j] else np.cross(z, p - o)
        return J

    def geometric_jacobian(self, q) -> np.ndarray:
        """6x6 Jacobian of the end-effector, rows [angular; translational].

        Expressed in base coordinates, the same row order as Drake's
        spatial velocity.
        """
        return self.pose_and_jacobian(q)[1]

    def pose_and_jacobian(self, q):
        """(4x4 end-effector pose in base coordinates, its 6x6 geometric Jacobian),
        from one pass over the DH frames."""
        X = self.frames(q)
        p = X[-1][:3, 3]
        J = np.zeros((6, NUM_JOINTS))
        for j in range(NUM_JOINTS):
            z, o = X[j][:3, 2], X[j][:3, 3]
            if self.prismatic[j]:
                J[3:, j] = z
            else:
                J[:3, j] = z
                J[3:, j] = np.cross(z, p - o)
        return X[-1], J
