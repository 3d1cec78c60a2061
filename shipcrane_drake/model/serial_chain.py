"""The arm's kinematics and gravity matrix as one compiled kernel (issue 17: speed).

The controllers query their model of the arm (``controller_model``) every
1 ms period: the IK needs the end-effector pose and Jacobian (Eq. 2.4-2.6),
the compensator G'(q) (Eq. 3.2-3.4). Through Drake each query is a Python
call into C++ with its context bookkeeping (3-11 us); here all three come
from one pass down the chain in a ``numba`` kernel (about 1 us).

:class:`SerialChain` reads everything from the controller's own
``MultibodyPlant`` and its context (so a ``ModelError``'s believed masses and
COMs are used): per joint i, the fixed poses X_PF (joint frame F on the
parent body) and X_CM (frame M on the child body), the axis in F, and
whether it slides; per body, its link, its COM and mass. The recursion is
Drake's own definition of the joints::

    X_W,child = X_W,parent X_PF X_FM(q_i) X_CM^-1
    X_FM = exp([a] q_i) (revolute), translation a q_i (prismatic)

with the axis a_i (world) = R_WF a and its origin o_i = p_WF. Columns of the
Jacobian at a point p: [a_i; a_i x (p - o_i)] (revolute), [0; a_i]
(prismatic). G'(q) = sum_b m_b J_b(q)^T (6 x 3), J_b the translational
Jacobian of body b's COM. The floating-point operations differ from Drake's
(another order), so the results equal Drake's to rounding, not bit for bit:
``tests/test_serial_chain.py`` checks them to 1e-12.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint

from shipcrane_drake.model.parameters import NUM_JOINTS


class SerialChain:
    """The arm of ``plant`` (bodies ``link_1``-``link_6`` on ``joint_1``-``joint_6``) for :func:`chain_kinematics`.

    Args:
        plant: the finalized controller plant (fixed base).
        context: a context of it, whose mass parameters are the believed ones.
        end_effector: the end-effector frame (fixed to a link or the payload).
    """

    def __init__(self, plant, context, end_effector):
        joints = [plant.GetJointByName(f"joint_{i}") for i in range(1, NUM_JOINTS + 1)]
        links = [joint.child_body() for joint in joints]
        for i, joint in enumerate(joints):
            expected_parent = "base" if i == 0 else links[i - 1].name()
            if joint.parent_body().name() != expected_parent:
                raise ValueError(f"SerialChain: {joint.name()} hangs from {joint.parent_body().name()}, "
                                 f"not {expected_parent}: not the serial arm of Appendix A")
        world = plant.world_frame()
        base = joints[0].parent_body()
        self.X_W_base = plant.CalcRelativeTransform(context, world, base.body_frame()).GetAsMatrix4()
        self.X_PF = np.array([j.frame_on_parent().GetFixedPoseInBodyFrame().GetAsMatrix4() for j in joints])
        self.X_MC = np.array([j.frame_on_child().GetFixedPoseInBodyFrame().inverse().GetAsMatrix4()
                              for j in joints])
        axes, prismatic = [], []
        for joint in joints:
            if isinstance(joint, RevoluteJoint):
                axes.append(joint.revolute_axis())
                prismatic.append(False)
            elif isinstance(joint, PrismaticJoint):
                axes.append(joint.translation_axis())
                prismatic.append(True)
            else:
                raise ValueError(f"SerialChain: {joint.name()} is a {joint.type_name()} joint")
        self.axis = np.array(axes, dtype=float)
        self.prismatic = np.array(prismatic, dtype=np.bool_)
        link_index = {link.index(): i for i, link in enumerate(links)}
        # Every body that moves with the arm: its link (0-5) and its pose in that link's frame.
        body_link, X_LB, mass, com = [], [], [], []
        for k in range(plant.num_bodies()):
            body = plant.get_body(type(links[0].index())(k))
            if body.index() == plant.world_body().index() or body.index() == base.index():
                continue
            holder = body
            while holder.index() not in link_index:
                parent = _parent_joint(plant, holder)
                if parent is None:
                    raise ValueError(f"SerialChain: body {body.name()} is not carried by the arm")
                holder = parent.parent_body()
            link = links[link_index[holder.index()]]
            body_link.append(link_index[holder.index()])
            X_LB.append(plant.CalcRelativeTransform(context, link.body_frame(), body.body_frame()).GetAsMatrix4())
            mass.append(body.get_mass(context))
            com.append(body.CalcCenterOfMassInBodyFrame(context))
        self.body_link = np.array(body_link, dtype=np.int64)
        self.X_LB = np.array(X_LB)
        self.mass = np.array(mass, dtype=float)
        self.com = np.array(com, dtype=float)
        ee_body = end_effector.body()
        holder = ee_body
        while holder.index() not in link_index:
            holder = _parent_joint(plant, holder).parent_body()
        self.end_effector_link = int(link_index[holder.index()])
        self.X_LE = (plant.CalcRelativeTransform(context, links[self.end_effector_link].body_frame(), ee_body.body_frame())
                     .multiply(end_effector.GetFixedPoseInBodyFrame()).GetAsMatrix4())
        # Outputs, reused by every call (the kernel overwrites them).
        self.pose = np.zeros((4, 4))
        self.jacobian = np.zeros((6, 6))
        self.gravity = np.zeros((6, 3))
        self._links = np.zeros((NUM_JOINTS, 4, 4))
        self._origins = np.zeros((NUM_JOINTS, 3))
        self._axes_world = np.zeros((NUM_JOINTS, 3))

    def evaluate(self, q, gravity: bool = True):
        """Fills ``pose`` (X_W,ee, 4x4), ``jacobian`` (6x6, rows [angular; translational], at the
        end effector, world = base coordinates) and, if ``gravity``, ``gravity`` (G'(q), 6x3).

        A non-finite q is refused (RuntimeError), as Drake refuses it: a NaN
        sensor reading stops the run at once instead of reaching the plant.
        """
        if not chain_kinematics(np.asarray(q, dtype=float), self.X_W_base, self.X_PF, self.X_MC, self.axis,
                         self.prismatic, self.body_link, self.X_LB, self.mass, self.com,
                         self.end_effector_link, self.X_LE, gravity, self._links, self._origins,
                         self._axes_world, self.pose, self.jacobian, self.gravity):
            raise RuntimeError(f"the controller model's joint positions are not finite: q = {np.asarray(q).tolist()}")


def _parent_joint(plant, body):
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.child_body().index() == body.index():
            return joint
    return None


@njit(cache=True, error_model="numpy")
def _multiply(A, B, out):  # pragma: no cover - compiled
    """out = A B for 4x4 rigid transforms (the last row is [0, 0, 0, 1])."""
    for r in range(3):
        for c in range(4):
            out[r, c] = A[r, 0] * B[0, c] + A[r, 1] * B[1, c] + A[r, 2] * B[2, c]
        out[r, 3] += A[r, 3]
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(cache=True, error_model="numpy")
def chain_kinematics(q, X_W_base, X_PF, X_MC, axis, prismatic, body_link, X_LB, mass, com,
                     ee_link, X_LE, want_gravity, links, origins, axes_world,
                     pose, jacobian, gravity):  # pragma: no cover - compiled
    """One pass down the chain (module docstring): link poses, then the pose and
    Jacobian of the end effector (Eq. 2.4-2.5) and G'(q) of Eq. 3.2. Returns
    False (and computes nothing) if q is not finite."""
    n = q.shape[0]
    for i in range(n):
        if not np.isfinite(q[i]):
            return False
    X_WF = np.empty((4, 4))
    X_FM = np.zeros((4, 4))  # its last row stays [0, 0, 0, 1] (np.eye's implementation costs ~1 s of JIT)
    X_FM[3, 3] = 1.0
    X_WM = np.empty((4, 4))
    parent = X_W_base
    for i in range(n):
        _multiply(parent, X_PF[i], X_WF)
        ax, ay, az = axis[i, 0], axis[i, 1], axis[i, 2]
        for r in range(3):
            axes_world[i, r] = X_WF[r, 0] * ax + X_WF[r, 1] * ay + X_WF[r, 2] * az
            origins[i, r] = X_WF[r, 3]
        # X_FM of the joint (Rodrigues for the unit axis, or a slide along it).
        for r in range(3):
            for c in range(4):
                X_FM[r, c] = 1.0 if r == c else 0.0
        if prismatic[i]:
            X_FM[0, 3] = ax * q[i]
            X_FM[1, 3] = ay * q[i]
            X_FM[2, 3] = az * q[i]
        else:
            s, c1 = np.sin(q[i]), 1.0 - np.cos(q[i])
            X_FM[0, 0] = 1.0 - c1 * (ay * ay + az * az)
            X_FM[1, 1] = 1.0 - c1 * (ax * ax + az * az)
            X_FM[2, 2] = 1.0 - c1 * (ax * ax + ay * ay)
            X_FM[0, 1] = c1 * ax * ay - s * az
            X_FM[1, 0] = c1 * ax * ay + s * az
            X_FM[0, 2] = c1 * ax * az + s * ay
            X_FM[2, 0] = c1 * ax * az - s * ay
            X_FM[1, 2] = c1 * ay * az - s * ax
            X_FM[2, 1] = c1 * ay * az + s * ax
        _multiply(X_WF, X_FM, X_WM)
        _multiply(X_WM, X_MC[i], links[i])
        parent = links[i]
    _multiply(links[ee_link], X_LE, pose)
    for i in range(n):
        a = axes_world[i]
        if prismatic[i]:
            for r in range(3):
                jacobian[r, i] = 0.0
                jacobian[3 + r, i] = a[r]
        else:
            dx = pose[0, 3] - origins[i, 0]
            dy = pose[1, 3] - origins[i, 1]
            dz = pose[2, 3] - origins[i, 2]
            jacobian[0, i] = a[0]
            jacobian[1, i] = a[1]
            jacobian[2, i] = a[2]
            jacobian[3, i] = a[1] * dz - a[2] * dy
            jacobian[4, i] = a[2] * dx - a[0] * dz
            jacobian[5, i] = a[0] * dy - a[1] * dx
    if not want_gravity:
        return True
    gravity[:, :] = 0.0
    p_L = np.empty(3)
    for b in range(mass.shape[0]):
        L = body_link[b]
        X = X_LB[b]
        for r in range(3):
            p_L[r] = X[r, 0] * com[b, 0] + X[r, 1] * com[b, 1] + X[r, 2] * com[b, 2] + X[r, 3]
        W = links[L]
        px = W[0, 0] * p_L[0] + W[0, 1] * p_L[1] + W[0, 2] * p_L[2] + W[0, 3]
        py = W[1, 0] * p_L[0] + W[1, 1] * p_L[1] + W[1, 2] * p_L[2] + W[1, 3]
        pz = W[2, 0] * p_L[0] + W[2, 1] * p_L[1] + W[2, 2] * p_L[2] + W[2, 3]
        m = mass[b]
        for i in range(L + 1):
            a = axes_world[i]
            if prismatic[i]:
                gravity[i, 0] += m * a[0]
                gravity[i, 1] += m * a[1]
                gravity[i, 2] += m * a[2]
            else:
                dx, dy, dz = px - origins[i, 0], py - origins[i, 1], pz - origins[i, 2]
                gravity[i, 0] += m * (a[1] * dz - a[2] * dy)
                gravity[i, 1] += m * (a[2] * dx - a[0] * dz)
                gravity[i, 2] += m * (a[0] * dy - a[1] * dx)
    return True
