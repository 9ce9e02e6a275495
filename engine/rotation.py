"""Unit quaternions ``q = (w, x, y, z)`` for the orientation of rigid bodies.

``R(q)`` maps body-frame vectors to the lab frame; body axis 1 is the
spheroid's symmetry (major) axis, so ``u = R(q) e_1``. With the body-frame
angular velocity ``w~`` the orientation evolves as ``dq/dt = q * (0, w~) / 2``.

Tests: ``tests/test_rotation.py`` and the symmetric-top test in
``tests/test_dynamics.py``.
"""
import numpy as np

from .jit import kernel


@kernel(inline="always")
def _rotate(w, x, y, z, vx, vy, vz):
    """Rotate ``v`` by the unit quaternion ``(w, x, y, z)``:
    ``v + 2 w (q_v x v) + 2 q_v x (q_v x v)``."""
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


@kernel(inline="always")
def rotate_to_lab(q, vx, vy, vz):
    """``R(q) v`` for a unit quaternion ``q`` (array of 4)."""
    return _rotate(q[0], q[1], q[2], q[3], vx, vy, vz)


@kernel(inline="always")
def rotate_to_body(q, vx, vy, vz):
    """``R(q)^T v``: the rotation by the conjugate quaternion."""
    return _rotate(q[0], -q[1], -q[2], -q[3], vx, vy, vz)


@kernel(inline="always")
def symmetry_axis(q):
    """The body's axis 1 in the lab frame, ``u = R(q) e_1``."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y))


@kernel(inline="always")
def quaternion_rate(q, wx, wy, wz):
    """``dq/dt = q * (0, w~) / 2`` for the body-frame angular velocity ``w~``."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    return (0.5 * (-x * wx - y * wy - z * wz),
            0.5 * (w * wx + y * wz - z * wy),
            0.5 * (w * wy + z * wx - x * wz),
            0.5 * (w * wz + x * wy - y * wx))


@kernel(inline="always")
def normalise(q):
    """Scale the quaternion (array of 4) to unit norm, in place."""
    norm = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    for k in range(4):
        q[k] /= norm


@kernel(inline="always")
def rotate_by_body_angle(q, ax, ay, az):
    """``q * exp((0, a) / 2)``: turn by the body-frame rotation vector ``a``.

    The exact rotation of angle ``|a|`` about ``a`` (norm preserving); used by
    the single-evaluation integrator with the mid-step angular velocity.
    """
    angle = np.sqrt(ax * ax + ay * ay + az * az)
    if angle == 0.0:
        return
    half = 0.5 * angle
    s = np.sin(half) / angle
    pw, px, py, pz = np.cos(half), ax * s, ay * s, az * s
    w, x, y, z = q[0], q[1], q[2], q[3]
    q[0] = w * pw - x * px - y * py - z * pz
    q[1] = w * px + x * pw + y * pz - z * py
    q[2] = w * py - x * pz + y * pw + z * px
    q[3] = w * pz + x * py - y * px + z * pw
    normalise(q)


def random_quaternions(rng, count):
    """Uniformly random orientations (normalised 4D Gaussian vectors)."""
    q = rng.normal(size=(count, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    return q
