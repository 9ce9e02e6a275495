"""Cubic periodic box with Lees–Edwards shear (flow x, gradient y, vorticity z).

The image of a particle one box up in ``y`` sits at ``x + offset`` and moves
faster by ``gammadot L`` along ``x``; ``offset = gammadot t L`` is kept modulo
``L``. Positions are stored in the lab frame with lab velocities (affine part
included), so the only places the shear enters are the minimum image and the
wrap below.

Tests: ``tests/test_box.py``.
"""
import numpy as np

from .jit import kernel


@kernel(inline="always")
def minimum_image(xi, yi, zi, xj, yj, zj, box_length, offset):
    """Separation ``r_j - r_i`` of the nearest Lees–Edwards image of ``j``.

    Returns ``(rx, ry, rz, image_y)``: ``image_y`` is the number of boxes the
    chosen image of ``j`` lies *below* ``j`` (``-1, 0, 1``, or more for
    positions far outside the box). Its velocity is that of ``j`` minus
    ``image_y * gammadot * L`` along ``x``.
    """
    # A multiplication by 1/L instead of three divisions: this runs for every
    # listed pair at every force evaluation (1/L is hoisted out of the loop).
    inv_box = 1.0 / box_length
    ry = yj - yi
    image_y = np.floor(ry * inv_box + 0.5)
    ry -= image_y * box_length
    rx = xj - xi - image_y * offset
    rx -= box_length * np.floor(rx * inv_box + 0.5)
    rz = zj - zi
    rz -= box_length * np.floor(rz * inv_box + 0.5)
    return rx, ry, rz, image_y


@kernel
def wrap_positions(pos, vel, box_length, offset, gammadot):
    """Bring every particle into ``[0, L)^3``, in place.

    Crossing the ``y`` boundary upwards moves a particle to the image below:
    ``y -= L``, ``x -= offset``, ``v_x -= gammadot L`` (and the reverse
    downwards), so the lab state stays the same physical configuration.
    """
    shift_velocity = gammadot * box_length
    for i in range(pos.shape[0]):
        y = pos[i, 1]
        cross = np.floor(y / box_length)
        y_new = y - cross * box_length
        # A particle a hair below a boundary gives y - cross L == L in
        # floating point: it then belongs to the next image (at y = 0).
        if y_new >= box_length:
            cross += 1.0
            y_new = 0.0
        elif y_new < 0.0:
            y_new = 0.0
        pos[i, 1] = y_new
        if cross != 0.0:
            pos[i, 0] -= cross * offset
            vel[i, 0] -= cross * shift_velocity
        for d in (0, 2):
            wrapped = pos[i, d] - box_length * np.floor(pos[i, d] / box_length)
            pos[i, d] = wrapped if 0.0 <= wrapped < box_length else 0.0


@kernel(inline="always")
def advance_offset(offset, gammadot, box_length, time_step):
    """Lees–Edwards offset after one more time step, kept in ``[0, L)``."""
    offset = offset + gammadot * box_length * time_step
    return offset - box_length * np.floor(offset / box_length)
