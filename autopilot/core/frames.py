"""Frames, quaternions and 3-vectors: the one convention used everywhere inside.

Convention (paper sec 2, paper-notes "Conventions"):
- World frame NED (x north, y east, z down); body frame FRD (x forward,
  y right, z down), as PX4 and MAVLink use on the wire, so no conversion is
  needed at the protocol edge except for units and array layout.
- Quaternions are Hamilton, scalar first, ``(w, x, y, z)``, and rotate body
  vectors into the world frame: ``v_world = R(q) v_body`` (eq 3).
- Angular velocity ``omega`` is expressed in the body frame (eq 4).
- Error quaternion ``q_err = q_d^-1 (x) q`` (eq 5): the rotation from the
  desired body frame to the actual one, expressed in the desired frame.

Quaternions and vectors are plain tuples of floats: on the control and
physics hot paths numpy costs 5-30x more per tiny operation
(see shared/design/performance-notes.md).
"""

from __future__ import annotations

import math

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

ZERO3: Vec3 = (0.0, 0.0, 0.0)
QUAT_IDENTITY: Quat = (1.0, 0.0, 0.0, 0.0)


def add(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a: Vec3, k: float) -> Vec3:
    return (a[0] * k, a[1] * k, a[2] * k)


def mul_elem(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] * b[0], a[1] * b[1], a[2] * b[2])


def dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec3, b: Vec3) -> Vec3:
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def norm(a: Vec3) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def is_finite3(a: Vec3) -> bool:
    # A sum is finite only when every term is (inf - inf is NaN); huge finite values
    # that overflow the sum are refused too, which is what callers want anyway.
    return math.isfinite(a[0] + a[1] + a[2])


def q_mul(p: Quat, q: Quat) -> Quat:
    """Hamilton product p (x) q."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    )


def q_conj(q: Quat) -> Quat:
    """Inverse of a unit quaternion (paper: complementary rotation)."""
    return (q[0], -q[1], -q[2], -q[3])


def q_norm(q: Quat) -> float:
    return math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])


def q_normalize(q: Quat) -> Quat:
    n = q_norm(q)
    if not (n > 1e-12) or not math.isfinite(n):
        return QUAT_IDENTITY
    k = 1.0 / n
    return (q[0] * k, q[1] * k, q[2] * k, q[3] * k)


def q_is_finite(q: Quat) -> bool:
    return all(math.isfinite(c) for c in q)


def q_error(q_d: Quat, q: Quat) -> Quat:
    """Eq 5: q_err = q_d^-1 (x) q."""
    return q_mul(q_conj(q_d), q)


def q_rotate(q: Quat, v: Vec3) -> Vec3:
    """R(q) v: a body vector expressed in the world frame (eq 3)."""
    w, x, y, z = q
    # v + 2w (qv x v) + 2 qv x (qv x v), the expanded form of eq 3.
    tx = 2.0 * (y * v[2] - z * v[1])
    ty = 2.0 * (z * v[0] - x * v[2])
    tz = 2.0 * (x * v[1] - y * v[0])
    return (
        v[0] + w * tx + (y * tz - z * ty),
        v[1] + w * ty + (z * tx - x * tz),
        v[2] + w * tz + (x * ty - y * tx),
    )


def q_rotate_inv(q: Quat, v: Vec3) -> Vec3:
    """R(q)^T v: a world vector expressed in the body frame."""
    return q_rotate((q[0], -q[1], -q[2], -q[3]), v)


def rot_matrix(q: Quat) -> tuple[Vec3, Vec3, Vec3]:
    """R(q) = I + 2 q0 [qv x] + 2 [qv x]^2 (eq 3), rows."""
    w, x, y, z = q
    return (
        (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )


def xi_times(q: Quat, w_body: Vec3) -> Quat:
    """q_dot = 1/2 Xi(q) omega (eq 4)."""
    qw, qx, qy, qz = q
    wx, wy, wz = w_body
    return (
        0.5 * (-qx * wx - qy * wy - qz * wz),
        0.5 * (qw * wx - qz * wy + qy * wz),
        0.5 * (qz * wx + qw * wy - qx * wz),
        0.5 * (-qy * wx + qx * wy + qw * wz),
    )


def q_exp(rotvec: Vec3) -> Quat:
    """Unit quaternion of the rotation vector ``rotvec`` (axis * angle, rad)."""
    angle = norm(rotvec)
    if not angle < 1e6:  # inf/NaN (or absurd) input: no rotation rather than an exception
        return QUAT_IDENTITY
    if angle < 1e-9:
        # Second-order series keeps exact-integration accuracy for tiny steps.
        h = 0.5
        return q_normalize((1.0 - angle * angle / 8.0, rotvec[0] * h, rotvec[1] * h, rotvec[2] * h))
    half = 0.5 * angle
    s = math.sin(half) / angle
    return (math.cos(half), rotvec[0] * s, rotvec[1] * s, rotvec[2] * s)


def q_integrate(q: Quat, w_body: Vec3, dt_s: float) -> Quat:
    """Exact exponential-map step for constant body rate: q (x) exp(1/2 w dt).

    Paper-notes eq 7: exact integration so a 720 deg flip ends where the
    integral of omega_d says. Inlined (exp, product, normalise): it runs twice
    per control step. The product of two unit quaternions is unit to round-off,
    so the renormalisation that stops round-off drift is the first-order
    1 / |p| ~ (3 - |p|^2) / 2, exact to double precision there; a q that is not
    near unit gets the full normalisation.
    """
    wx, wy, wz = w_body
    rx, ry, rz = wx * dt_s, wy * dt_s, wz * dt_s
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle < 1e-9:  # hover on a zero rate: q_exp's second-order series, here (a held reference every step)
        s = 0.5
        ew = 1.0 - angle * angle / 8.0
    elif angle < 1e6:
        half = 0.5 * angle
        s = math.sin(half) / angle
        ew = math.cos(half)
    else:  # inf/NaN (or absurd) rate: no rotation, as q_exp gives
        return q_normalize(q)
    ex = rx * s
    ey = ry * s
    ez = rz * s
    pw, px, py, pz = q
    w = pw * ew - px * ex - py * ey - pz * ez
    x = pw * ex + px * ew + py * ez - pz * ey
    y = pw * ey - px * ez + py * ew + pz * ex
    z = pw * ez + px * ey - py * ex + pz * ew
    n2 = w * w + x * x + y * y + z * z
    if 0.999999 < n2 and n2 < 1.000001:
        k = 1.5 - 0.5 * n2
        return (w * k, x * k, y * k, z * k)
    return q_normalize((w, x, y, z))


def q_from_axis_angle(axis: Vec3, angle_rad: float) -> Quat:
    n = norm(axis)
    if n < 1e-12:
        return QUAT_IDENTITY
    s = math.sin(0.5 * angle_rad) / n
    return (math.cos(0.5 * angle_rad), axis[0] * s, axis[1] * s, axis[2] * s)


def q_angle_rad(q: Quat) -> float:
    """Rotation angle of q in [0, pi], treating q and -q as the same attitude."""
    vn = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return 2.0 * math.atan2(vn, abs(q[0]))


def q_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Quat:
    """ZYX (yaw, pitch, roll) Tait-Bryan angles, aerospace convention."""
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def q_to_euler(q: Quat) -> Vec3:
    """(roll, pitch, yaw) in rad, ZYX. For display only: singular at +-90 deg pitch."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    sp = 2 * (w * y - z * x)
    pitch = math.asin(max(-1.0, min(1.0, sp)))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return (roll, pitch, yaw)


def tilt_rad(q: Quat) -> float:
    """Angle between body z (down) and world down: 0 level, pi inverted."""
    w, x, y, z = q
    c = 1 - 2 * (x * x + y * y)  # R[2][2]
    return math.acos(max(-1.0, min(1.0, c)))
