"""Attitude quaternions in casadi form (symbolic SX/MX or numeric DM).

Convention: ``q = [w, x, y, z]`` (scalar first), Hamilton product, unit norm.
``dcm(q)`` maps body-frame components to reference-frame components, and the
kinematics are ``q' = q (x) [0, omega] / 2`` with ``omega`` the body's inertial
angular velocity in body axes (rad/s).
"""

from __future__ import annotations

import casadi as ca


def multiply(p, q):
    """Hamilton product ``p (x) q`` (apply ``q`` first, then ``p``).

    Parameters
    ----------
    p, q : casadi.SX, casadi.MX or casadi.DM
        Quaternions ``[w, x, y, z]``.

    Returns
    -------
    casadi expression
        The product quaternion (4 x 1).
    """
    pw, pv = p[0], p[1:4]
    qw, qv = q[0], q[1:4]
    return ca.vertcat(pw * qw - ca.dot(pv, qv), pw * qv + qw * pv + ca.cross(pv, qv))


def conjugate(q):
    """Inverse rotation of a unit quaternion.

    Parameters
    ----------
    q : casadi.SX, casadi.MX or casadi.DM
        Unit quaternion ``[w, x, y, z]`` (dimensionless).

    Returns
    -------
    casadi expression
        ``[w, -x, -y, -z]``.
    """
    return ca.vertcat(q[0], -q[1:4])


def dcm(q):
    """Body-to-reference direction-cosine matrix of a unit quaternion.

    Parameters
    ----------
    q : casadi.SX, casadi.MX or casadi.DM
        Unit quaternion ``[w, x, y, z]`` (dimensionless).

    Returns
    -------
    casadi expression
        3 x 3 matrix mapping body components to reference components.
    """
    w, x, y, z = q[0], q[1], q[2], q[3]
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        ca.horzcat(2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        ca.horzcat(2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def rate(q, omega):
    """Quaternion derivative for body-axis angular velocity ``omega``.

    Parameters
    ----------
    q : casadi.SX, casadi.MX or casadi.DM
        Unit quaternion ``[w, x, y, z]`` (dimensionless).
    omega : casadi expression
        Inertial angular velocity in body axes, rad/s (3 x 1).

    Returns
    -------
    casadi expression
        ``q' = q (x) [0, omega] / 2``, 1/s (4 x 1).
    """
    return 0.5 * multiply(q, ca.vertcat(0, omega))


def from_axis_angle(axis, angle):
    """Rotation by ``angle`` about the unit vector ``axis`` (reference frame).

    Parameters
    ----------
    axis : casadi expression
        Unit rotation axis (3 x 1).
    angle : float or casadi expression
        Rotation angle, rad.

    Returns
    -------
    casadi expression
        Unit quaternion (4 x 1).
    """
    return ca.vertcat(ca.cos(angle / 2), ca.sin(angle / 2) * axis)


def from_gibbs(v):
    """Unit quaternion of the chart ``v = 2 q_vec / q_w``; smooth at ``v = 0``.

    Parameters
    ----------
    v : casadi expression
        Chart coordinates, rad to first order (the rotation vector for small
        angles, exactly ``2 tan(angle/2)`` along the axis) (3 x 1).

    Returns
    -------
    casadi expression
        Unit quaternion with ``w > 0`` (4 x 1).
    """
    return ca.vertcat(1, v / 2) / ca.sqrt(1 + ca.dot(v, v) / 4)


def gibbs_rate(q, qdot):
    """Time derivative of the chart ``v = 2 q_vec / q_w`` of :func:`from_gibbs`.

    Parameters
    ----------
    q : casadi.SX, casadi.MX or casadi.DM
        Unit quaternion ``[w, x, y, z]`` (dimensionless). Rotations below pi (``w != 0``).
    qdot : casadi expression
        Quaternion rate, 1/s (4 x 1).

    Returns
    -------
    casadi expression
        ``dv/dt``, rad/s to first order (3 x 1).
    """
    return 2 * (qdot[1:4] * q[0] - q[1:4] * qdot[0]) / q[0] ** 2


def rotation_vector(q):
    """Exact rotation vector (axis times angle) of ``q``, short way round.

    Parameters
    ----------
    q : casadi.SX, casadi.MX or casadi.DM
        Unit quaternion ``[w, x, y, z]`` (dimensionless).

    Returns
    -------
    casadi expression
        Rotation vector, rad (3 x 1).
    """
    s = ca.norm_2(q[1:4])
    return ca.if_else(s > 1e-12, angle(q) / s, 2) * ca.if_else(q[0] >= 0, 1, -1) * q[1:4]


def error_vector(q):
    """Small-angle rotation vector of ``q``: ``2 q_vec`` on the short way round.

    Parameters
    ----------
    q : casadi.SX, casadi.MX or casadi.DM
        Unit quaternion ``[w, x, y, z]`` (dimensionless).

    Returns
    -------
    casadi expression
        Rotation vector to first order, rad (3 x 1).
    """
    return 2 * ca.if_else(q[0] >= 0, 1, -1) * q[1:4]


def angle(q):
    """Rotation angle of ``q``, exact at any size.

    Parameters
    ----------
    q : casadi.SX, casadi.MX or casadi.DM
        Unit quaternion ``[w, x, y, z]`` (dimensionless).

    Returns
    -------
    casadi expression
        Angle, rad (0..pi).
    """
    return 2 * ca.atan2(ca.norm_2(q[1:4]), ca.fabs(q[0]))
