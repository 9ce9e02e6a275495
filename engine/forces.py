"""Contact forces and torques (docs/model.md, sections 3 and 4).

For a pair in contact (``delta < 1``), the force on ``i`` is

    F_el = -k_e (1 - delta) grad_r delta            (elastic, from V = k_e (1 - delta)^2 / 2)
    F_dis = -k_d vC,   vC = v_i(r_C) - v_j(r_C)      (dissipative, at the contact point)

with ``v_k(r_C) = v_k + w_k x (r_C - r_k)`` and ``v_j`` the velocity of the
Lees–Edwards image of ``j``. The force on ``j`` is ``-(F_el + F_dis)``; each
particle's torque is its arm ``r_C - r_k`` crossed with the force on it, so the
pair conserves momentum and angular momentum exactly.

With a finite cap ``mu`` the part of ``F_dis`` perpendicular to the contact
normal is limited to ``mu |F_el|``, its direction kept.

The kernels are compiled once per combination of the literal flags
``spheroid`` (Perram–Wertheim solve, or the sphere closed form) and ``capped``
(whether ``mu`` applies), so a sphere scene or an uncapped scene runs code
that contains neither the solver nor the cap.

Tests: ``tests/test_forces.py``.
"""
import numba as nb
import numpy as np
from numba import literally

from .barrier import fetch_add
from .box import minimum_image
from .contact import (WINDOW_AXIS_I, WINDOW_AXIS_J, WINDOW_INPUT_ROWS, WINDOW_LAM_START,
                      WINDOW_RESULTS, WINDOW_SEPARATION, WINDOW_SHAPE_I, WINDOW_SHAPE_J,
                      WINDOW_VECTOR, pad_window, separated_along_centre_line,
                      sphere_contact, spheroid_contact, spheroid_contact_window,
                      store_window_result)
from .jit import kernel
from .records import TEAM_DEAL, PairWindow


@kernel(inline="always")
def pair_separation(k, first, partner, pos, axis, semi_major, semi_minor, box_length,
                    offset, spheroid):
    """Separation of listed pair ``k`` and whether it may touch.

    Returns ``(rx, ry, rz, image_y, near)``: ``r = r_j - r_i`` of the
    Lees–Edwards minimum image (``box.minimum_image``), and ``near`` false
    when cheap tests prove the pair apart: its bounding spheres (radius the
    semi-major axis) do not overlap, or, for spheroids, the plane normal to
    the centre line separates it (``contact.separated_along_centre_line``).
    No branch depends on the data (``&`` on booleans), so that the first
    loop of ``solve_pair_window`` has none.

    The per-pair helpers take the arrays of the records (``engine.records``)
    one by one, unpacked by the kernel that loops over the pairs: a record
    field read inside the pair loop costs numba an atomic reference count
    increment and decrement per array and pair (docs/performance.md).

    A particle index read from the pair list is made unsigned
    (``np.uint64``) here and in every pair loop before it indexes an array:
    numba wraps a negative signed index around, a shift, a mask and an add
    per array and index, which an unsigned one does without (the sphere
    step at ``N = 1024`` ran 8 % faster; docs/performance.md, "Unsigned
    particle indices"). Compare it with a block's bounds signed, as read
    (``partner[k] >= end``): numba compares an unsigned with a signed
    integer as float64."""
    i = np.uint64(first[k])
    j = np.uint64(partner[k])
    rx, ry, rz, image_y = minimum_image(pos[i, 0], pos[i, 1], pos[i, 2],
                                        pos[j, 0], pos[j, 1], pos[j, 2],
                                        box_length, offset)
    reach = semi_major[i] + semi_major[j]
    near = rx * rx + ry * ry + rz * rz < reach * reach
    if spheroid:
        near = near & (not separated_along_centre_line(
            (rx, ry, rz), (axis[i, 0], axis[i, 1], axis[i, 2]),
            (axis[j, 0], axis[j, 1], axis[j, 2]), (semi_major[i], semi_minor[i]),
            (semi_major[j], semi_minor[j])))
    return rx, ry, rz, image_y, near


@kernel(inline="always")
def pair_contact(k, first, partner, pos, axis, semi_major, semi_minor, pair_lam, params,
                 offset, spheroid):
    """Geometry of listed pair ``k`` (arguments as in ``pair_separation``;
    ``params`` a ``records.Params``).

    Returns ``(delta, grad_x, grad_y, grad_z, arm_x, arm_y, arm_z, rx, ry, rz,
    image_y, iterations)``. Only pairs in contact (``delta < 1``) get their
    geometry: when ``pair_separation`` proves the pair apart ``delta = inf``
    and the solve is skipped, and a spheroid solve stops as soon as it proves
    ``delta >= 1`` (``delta`` is then only a lower bound). Updates the pair's
    warm-start ``pair_lam`` whenever a spheroid solve runs to convergence (an
    early exit keeps the old one).
    """
    rx, ry, rz, image_y, near = pair_separation(k, first, partner, pos, axis, semi_major,
                                                semi_minor, params.box_length, offset,
                                                spheroid)
    if not near:
        return (np.inf, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, rx, ry, rz, image_y, 0)
    i = np.uint64(first[k])
    j = np.uint64(partner[k])
    if spheroid:
        (delta, gx, gy, gz, ax, ay, az, lam, iterations) = spheroid_contact(
            (rx, ry, rz), (axis[i, 0], axis[i, 1], axis[i, 2]),
            (axis[j, 0], axis[j, 1], axis[j, 2]), (semi_major[i], semi_minor[i]),
            (semi_major[j], semi_minor[j]), pair_lam[k], params.tolerance, 1.0)
        pair_lam[k] = lam
        return (delta, gx, gy, gz, ax, ay, az, rx, ry, rz, image_y, iterations)
    delta, gx, gy, gz, ax, ay, az = sphere_contact((rx, ry, rz), semi_major[i],
                                                   semi_major[j])
    return (delta, gx, gy, gz, ax, ay, az, rx, ry, rz, image_y, 0)


@kernel(inline="always")
def cap_tangential(fx, fy, fz, nx, ny, nz, limit):
    """Limit the part of ``f`` perpendicular to the unit normal ``n`` to
    ``limit`` in magnitude, keeping its direction; the normal part is kept."""
    fn = fx * nx + fy * ny + fz * nz
    tx = fx - fn * nx
    ty = fy - fn * ny
    tz = fz - fn * nz
    t2 = tx * tx + ty * ty + tz * tz
    if t2 > limit * limit:
        scale = limit / np.sqrt(t2)
        tx *= scale
        ty *= scale
        tz *= scale
    return fn * nx + tx, fn * ny + ty, fn * nz + tz


@kernel(inline="always")
def dissipative_force(contact_velocity, grad, elastic, params, capped):
    """``F_dis = -k_d vC`` (``contact_velocity`` the 3-tuple ``vC``), its
    part perpendicular to the normal (along ``grad`` = ``grad delta``, a
    3-tuple) capped at ``mu |F_el|`` when ``capped``; ``elastic`` is
    ``-k_e (1 - delta)`` so that ``F_el = elastic * grad``."""
    vcx, vcy, vcz = contact_velocity
    gx, gy, gz = grad
    k_d, mu = params.k_d, params.mu
    dx = -k_d * vcx
    dy = -k_d * vcy
    dz = -k_d * vcz
    if capped:
        grad_norm = np.sqrt(gx * gx + gy * gy + gz * gz)
        if grad_norm > 0.0:
            dx, dy, dz = cap_tangential(dx, dy, dz, gx / grad_norm, gy / grad_norm,
                                        gz / grad_norm, mu * abs(elastic) * grad_norm)
    return dx, dy, dz


@kernel(inline="always")
def contact_velocity(i, j, geometry, vel, omega, shear_velocity):
    """``vC = v_i(r_C) - v_j(r_C)`` split as ``(v_ij, vR_ij)`` (docs/model.md eq. (5.10)):
    ``v_ij = v_i - v_j`` with the image shift and
    ``vR_ij = w_i x (r_C - r_i) - w_j x (r_C - r_j)``; ``geometry`` is the
    pair's ``pair_contact`` tuple."""
    _, _, _, _, arm_x, arm_y, arm_z, rx, ry, rz, image_y, _ = geometry
    # arm of j: r_C - r_j = (r_C - r_i) - r
    bx = arm_x - rx
    by = arm_y - ry
    bz = arm_z - rz
    tx = vel[i, 0] - vel[j, 0] + image_y * shear_velocity
    ty = vel[i, 1] - vel[j, 1]
    tz = vel[i, 2] - vel[j, 2]
    wix, wiy, wiz = omega[i, 0], omega[i, 1], omega[i, 2]
    wjx, wjy, wjz = omega[j, 0], omega[j, 1], omega[j, 2]
    qx = (wiy * arm_z - wiz * arm_y) - (wjy * bz - wjz * by)
    qy = (wiz * arm_x - wix * arm_z) - (wjz * bx - wjx * bz)
    qz = (wix * arm_y - wiy * arm_x) - (wjx * by - wjy * bx)
    return tx, ty, tz, qx, qy, qz


@kernel(inline="always")
def contact_force_torques(i, j, geometry, vel, omega, shear_velocity, params, capped):
    """Force on ``i`` and torques on ``i`` and ``j`` of a pair in contact, from
    its geometry (``pair_contact``) and the velocities. Returns
    ``(fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz)``."""
    delta, gx, gy, gz, ax, ay, az, rx, ry, rz, _, _ = geometry
    elastic = -params.k_e * (1.0 - delta)
    tx, ty, tz, qx, qy, qz = contact_velocity(i, j, geometry, vel, omega, shear_velocity)
    dx, dy, dz = dissipative_force((tx + qx, ty + qy, tz + qz), (gx, gy, gz), elastic,
                                   params, capped)
    fx = elastic * gx + dx
    fy = elastic * gy + dy
    fz = elastic * gz + dz
    # torque on j: its arm (arm_i - r) crossed with the force -f on it
    bx = ax - rx
    by = ay - ry
    bz = az - rz
    return (fx, fy, fz, ay * fz - az * fy, az * fx - ax * fz, ax * fy - ay * fx,
            bz * fy - by * fz, bx * fz - bz * fx, by * fx - bx * fy)


# -- Summing pair terms into particle totals -----------------------------------
#
# The total on a particle is summed in one fixed order, whatever the number of
# threads: first the pairs in which it is the second member, then its own row,
# each by increasing pair index. A serial pass over the pairs that adds every
# pair's terms to both particles as it goes produces exactly that order (pairs
# are listed by first member, so all pairs with first member below ``p`` come
# before ``p``'s row). With threads, the particles are cut into contiguous
# blocks, one per thread (``block_plan``). Pairs within a block are done by
# that serial pass; pairs that cross blocks are computed beforehand, in
# parallel, and stored; each block starts its totals from the stored terms of
# the pairs that reach it from earlier blocks, and adds the stored terms of its
# own crossing pairs at their place in its rows. Every pair is computed once,
# and the result is bit for bit the same for any cut into blocks
# (``tests/test_engine_api.py``). With one block per particle this is the
# classic two-pass scheme: every pair stored, then summed per particle.
#
# Spheres pair by pair (below ``system.SPHERE_WINDOW_MIN_N``) do without the
# stored terms: each of a crossing pair's two blocks computes the pair itself,
# at the same place in its sums, and adds its own half. The same inputs give
# the same terms, so the same bits; a crossing pair costs two contacts
# instead of one, but no pass of its own, no barrier before the blocks' passes,
# and no stored terms that one core writes and the other reads (at N = 1024 a
# sixth of the pairs cross; docs/performance.md, "Crossing pairs computed
# twice"). Spheroids cannot: the solve updates the pair's warm start.
#
# Once a block's serial pass has reached the end of particle ``p``'s row, no
# later pair touches ``p``: its total is final, and the integrator may move it
# at once (``engine.integrate`` does that block by block, in the same parallel
# loop).


#: What a crossing pair costs the block whose rows hold it and the block of
#: its other member, as shares of what an own pair costs, where the block's
#: pass takes its rows in windows (spheroids, ``solve_pair_window``; spheres
#: from ``system.SPHERE_WINDOW_MIN_N``, ``own_sphere_pairs``): in the rows the
#: pair's place in a window and the addition of its stored terms, in the
#: columns the addition of its stored terms, against the tests, the solve
#: and the terms of an own pair. The crossing pairs' own work is shared out
#: by ``cross_block_pair_forces`` (or dealt, in a team) and weighs on no cut.
#: Measured as the costs at which the cut falls where both blocks' parts of
#: a step take the same time on one thread (tests/cut_balance_bench.py,
#: docs/performance.md, "Where the cut balances"); only the difference of
#: the two moves the cut, so the columns' share is folded into the rows'.
WINDOWED_CROSSING_COSTS = (0.2, 0.0)
#: The same where the block passes compute a crossing pair themselves
#: (spheres pair by pair, ``block_forces``): a contact and half its
#: additions in each block, about an own pair; the other member's block
#: finds it through its columns, which costs a tenth more (measured as
#: above).
COMPUTED_CROSSING_COSTS = (1.0, 1.1)
#: Rounds of ``block_plan``'s cut: each moves it by the costs under the last.
CUT_ROUNDS = 3


@kernel
def block_plan(first, partner, n, blocks, crossing_costs, shares):
    """Cut ``n`` particles into ``blocks`` contiguous blocks, block ``b``
    with about ``shares[b]`` of the work (``shares`` sum to 1: equal, or
    for a team whose threads ran at different speeds ``System.team_shares``).
    Returns ``(block_bounds, crossing)``: block ``b`` is particles
    ``block_bounds[b] .. block_bounds[b+1] - 1`` (at least one each), and
    ``crossing`` lists, in increasing order, the pairs whose members lie in
    different blocks.

    The work of a block is its own pairs plus, for each crossing pair,
    ``crossing_costs[0]`` if its rows hold it (the block of its first
    member) and ``crossing_costs[1]`` if not (``WINDOWED_CROSSING_COSTS``
    where crossing pairs are computed apart, ``COMPUTED_CROSSING_COSTS``
    where both blocks compute them). Starting from sizes in the ratio of
    the shares, each of ``CUT_ROUNDS`` rounds moves each cut halfway to
    where the running sum of the work, reckoned with the last round's
    blocks, reaches ``shares[0] + ... + shares[b - 1]`` of the total. Why:
    pairs are listed in the row of their lower-numbered member, so the
    first block's rows hold every pair that crosses the cut between two
    blocks, and at equal sizes it screened half as many pairs again as the
    second (``alpha = 2``, ``N = 1024``). The cut does not change a bit of
    the result (``tests/test_engine_api.py``)."""
    # the share of the work below cut b: shares[0] + ... + shares[b - 1]
    below = np.zeros(blocks)
    for b in range(1, blocks):
        below[b] = below[b - 1] + shares[b - 1]
    bounds = np.empty(blocks + 1, dtype=np.int64)
    bounds[0] = 0
    for b in range(1, blocks):
        bounds[b] = min(max(np.int64(np.rint(n * below[b])), bounds[b - 1] + 1),
                        n - (blocks - b))
    bounds[blocks] = n
    block_of = np.empty(n, dtype=np.int64)
    work = np.zeros(n + 1)
    for _ in range(CUT_ROUNDS if blocks > 1 else 0):
        for b in range(blocks):
            block_of[bounds[b]:bounds[b + 1]] = b
        work[:] = 0.0
        for k in range(first.shape[0]):
            i = first[k]
            j = partner[k]
            if block_of[i] == block_of[j]:
                work[i + 1] += 1.0
            else:
                work[i + 1] += crossing_costs[0]
                work[j + 1] += crossing_costs[1]
        for i in range(n):
            work[i + 1] += work[i]  # the work of particles 0 .. i
        particle = 0
        for b in range(1, blocks):
            share = work[n] * below[b]
            while particle < n and work[particle] < share:
                particle += 1
            # Halfway to the new cut: moving the cut moves pairs between
            # own and crossing, and the full step overshoots (it swung
            # between two cuts 3 % apart in work for spheres at N = 1024).
            cut = (bounds[b] + particle) // 2
            # at least one particle in every block
            bounds[b] = min(max(cut, bounds[b - 1] + 1), n - (blocks - b))
    for b in range(blocks):
        block_of[bounds[b]:bounds[b + 1]] = b
    count = 0
    for k in range(first.shape[0]):
        if block_of[first[k]] != block_of[partner[k]]:
            count += 1
    crossing = np.empty(count, dtype=np.int64)
    count = 0
    for k in range(first.shape[0]):
        if block_of[first[k]] != block_of[partner[k]]:
            crossing[count] = k
            count += 1
    return bounds, crossing


@kernel(error_model="numpy")
def crossing_pair_share(share, first_ticket, pairs, config, bodies, params, scratch,
                        spheroid, capped):
    """``cross_block_pair_forces`` for share ``share`` of the ``shares``
    (one per block of ``scratch.bounds``), in runs of ``PAIR_RUN``
    consecutive entries of ``scratch.crossing`` (a serial loop: as the body
    of a parallel loop it would pay numba's reference counting on every
    pair). With ``first_ticket < 0`` the share is the runs ``share, share +
    shares, ...``. Otherwise the runs are dealt: all shares run at once, as
    the tasks of a team (``integrate.team_task``), and each takes the next
    run from the counter ``scratch.team[TEAM_DEAL]`` (an atomic add, whose
    value at the start of this pass is ``first_ticket``) until the runs are
    gone, so a task that was slowed takes fewer. Each share makes one claim
    past the last run, so a pass raises the counter by exactly the runs plus
    the shares. Which task computes a pair changes no bit: a pair's terms
    are stored, and summed later in a fixed order. Spheroids solve a run as
    a window (``solve_listed_pairs``), as a block's own pairs are solved:
    the same bits as the scalar solve, in vector lanes."""
    crossing, touching, team = scratch.crossing, scratch.touching, scratch.team
    pair_force, pair_torque_i, pair_torque_j = (scratch.pair_force, scratch.pair_torque_i,
                                                scratch.pair_torque_j)
    first, partner, pair_lam = pairs.first, pairs.partner, pairs.lam
    pos, vel, omega, axis, offset = (config.pos, config.vel, config.omega, config.axis,
                                     config.offset)
    semi_major, semi_minor = bodies.semi_major, bodies.semi_minor
    shares = scratch.bounds.shape[0] - 1
    shear_velocity = params.gammadot * params.box_length
    count = crossing.shape[0]
    runs = (count + PAIR_RUN - 1) // PAIR_RUN
    dealt = first_ticket >= 0
    iterations_total = 0
    if spheroid:
        lanes = new_pair_window()
        window, result, outcome, solve = (lanes.columns, lanes.result, lanes.outcome,
                                          lanes.solve)
    run = fetch_add(team, TEAM_DEAL, 1) - first_ticket if dealt else np.int64(share)
    while run < runs:
        run_start = run * PAIR_RUN
        run_end = min(count, run_start + PAIR_RUN)
        solves = 0
        for m in range(run_start, run_end):
            k = crossing[m]
            touching[k] = False
            if spheroid:
                # the listing loop of solve_pair_window, for crossing pairs
                rx, ry, rz, image_y, near = pair_separation(
                    k, first, partner, pos, axis, semi_major, semi_minor,
                    params.box_length, offset, True)
                window[WINDOW_SEPARATION, solves] = rx
                window[WINDOW_SEPARATION + 1, solves] = ry
                window[WINDOW_SEPARATION + 2, solves] = rz
                window[_WINDOW_IMAGE_Y, solves] = image_y
                solve[solves] = k
                solves += near
            else:
                geometry = pair_contact(k, first, partner, pos, axis, semi_major,
                                        semi_minor, pair_lam, params, offset, False)
                if geometry[0] < 1.0:
                    store_pair_terms(k, contact_force_torques(
                        np.uint64(first[k]), np.uint64(partner[k]), geometry, vel, omega, shear_velocity,
                        params, capped), touching, pair_force, pair_torque_i,
                        pair_torque_j)
        if spheroid:
            solve_listed_pairs(solves, pairs, config, bodies, params, lanes)
            for lane in range(solves):
                k = solve[lane]
                geometry = window_geometry(lane, window, result, outcome)
                iterations_total += geometry[11]
                if geometry[0] < 1.0:
                    store_pair_terms(k, contact_force_torques(
                        np.uint64(first[k]), np.uint64(partner[k]), geometry, vel, omega, shear_velocity,
                        params, capped), touching, pair_force, pair_torque_i,
                        pair_torque_j)
        run = fetch_add(team, TEAM_DEAL, 1) - first_ticket if dealt else run + shares
    return iterations_total


@kernel(inline="always")
def store_pair_terms(k, terms, touching, pair_force, pair_torque_i, pair_torque_j):
    """Store the terms of crossing pair ``k`` in contact
    (``contact_force_torques``) in the arrays of ``records.Scratch``, and
    mark it touching."""
    fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz = terms
    touching[k] = True
    pair_force[k, 0] = fx
    pair_force[k, 1] = fy
    pair_force[k, 2] = fz
    pair_torque_i[k, 0] = tix
    pair_torque_i[k, 1] = tiy
    pair_torque_i[k, 2] = tiz
    pair_torque_j[k, 0] = tjx
    pair_torque_j[k, 1] = tjy
    pair_torque_j[k, 2] = tjz


#: ``cross_block_pair_forces`` deals the crossing pairs out in runs of this
#: many, in turn to its parallel tasks, so that each task gets pairs from all
#: along the list (their cost varies: apart, touching, solved or not); whole
#: runs keep each task's writes to its own cache lines.
PAIR_RUN = 64


@kernel(parallel=True)
def cross_block_pair_forces(pairs, config, bodies, params, scratch, spheroid, capped):
    """Terms of the pairs listed in ``scratch.crossing`` (those whose members
    lie in different blocks of ``scratch.bounds``), in parallel, dealt to one
    task per block: ``scratch.touching[k]`` says whether pair ``k`` is in
    contact, and only then are its force on ``i`` and torques on ``i`` and
    ``j`` written (``scratch.pair_*``). Other pairs are left as they were.
    Returns the number of contact-solver iterations (0 for spheres)."""
    iterations = 0
    for task in nb.prange(scratch.bounds.shape[0] - 1):
        share = np.uint64(task)  # one compiled callee (see sum_pair_forces)
        iterations += crossing_pair_share(share, -1, pairs, config, bodies, params,
                                          scratch, spheroid, capped)
    return iterations


#: Pairs a block pass of spheroids takes at a time (``own_spheroid_pairs``):
#: enough for the vectorised solve, few enough that the window stays in the
#: L1 cache.
PAIR_WINDOW = 64
# a run of crossing pairs is solved as one window (crossing_pair_share)
assert PAIR_RUN <= PAIR_WINDOW
# a window's solves padded to whole vectors fit in it (contact.pad_window)
assert PAIR_WINDOW % WINDOW_VECTOR == 0

#: Pairs a sphere pass takes at a time when ``scratch.sphere_windows``
#: (``own_sphere_pairs``): 8 kB of separations, which stay in the L1 cache.
SPHERE_WINDOW = 256

#: Rows of a window beyond those the solve reads (``contact.WINDOW_*``):
#: the image count ``image_y`` of ``box.minimum_image``.
_WINDOW_IMAGE_Y = WINDOW_INPUT_ROWS
_WINDOW_ROWS = WINDOW_INPUT_ROWS + 1


@kernel(inline="always")
def new_pair_window():
    """A ``records.PairWindow`` for ``solve_pair_window``."""
    return PairWindow(np.empty((_WINDOW_ROWS, PAIR_WINDOW)),
                      np.empty(WINDOW_RESULTS * PAIR_WINDOW),
                      np.empty(PAIR_WINDOW, dtype=np.int64),
                      np.empty(PAIR_WINDOW, dtype=np.int64),
                      np.empty(PAIR_WINDOW, dtype=np.int64))


@kernel(inline="always")
def solve_pair_window(span, block_end, holds_crossing, pairs, config, bodies, params,
                      scratch, lanes):
    """Listed pairs ``span[0] .. span[1] - 1`` (at most ``PAIR_WINDOW``) up
    to their contact geometry, in the ``records.PairWindow`` ``lanes``.
    Returns ``(solves, visits)``: ``lanes.visit[:visits]`` are the pairs a
    pass must add, in increasing order, the own pairs (partner below
    ``block_end``) that may touch and the crossing ones in contact
    (``scratch.touching``); the own ones are, in the same order,
    ``lanes.solve[:solves]``, and the ``m``-th of them has its separation
    and image in ``lanes.columns`` and its solve in ``lanes.result`` and
    ``lanes.outcome`` (read them with ``window_geometry``). Only where
    ``holds_crossing`` (a constant at each call: the rows of a block that
    ends below ``N``) can a partner lie at ``block_end`` or above.

    Four loops: the cheap tests (``pair_separation``) list, without a
    branch on the data, the pairs that may touch and the entries to visit;
    the pairs that may touch are copied into the columns; ``contact.
    spheroid_contact_window`` solves them in vector lanes; the rare pair it
    leaves is solved by ``contact.spheroid_contact``, and every solved pair's
    warm start is updated. Why: the solve of one pair is a chain of
    dependent operations, and whether a pair is near, or needs one iteration
    or two, is a coin toss; lanes without branches do several pairs' work at
    once (docs/performance.md). A crossing pair skips the tests: the
    crossing pass made them and solved it (the cut on one thread cost 1.12x
    one block for ``alpha = 1.02`` with them, 1.08-1.10x without;
    docs/performance.md, "What the cut costs, and which thread waits")."""
    window, solve, visit = lanes.columns, lanes.solve, lanes.visit
    first, partner, touching = pairs.first, pairs.partner, scratch.touching
    pos, axis, offset = config.pos, config.axis, config.offset
    semi_major, semi_minor = bodies.semi_major, bodies.semi_minor
    box_length = params.box_length
    solves = 0
    visits = 0
    for k in range(span[0], span[1]):
        visit[visits] = k
        if holds_crossing and partner[k] >= block_end:
            visits += touching[k]
            continue
        rx, ry, rz, image_y, near = pair_separation(k, first, partner, pos, axis,
                                                    semi_major, semi_minor, box_length,
                                                    offset, True)
        # Written at the next free column whatever the tests say; kept (the
        # column advances) only for a pair that may touch.
        window[WINDOW_SEPARATION, solves] = rx
        window[WINDOW_SEPARATION + 1, solves] = ry
        window[WINDOW_SEPARATION + 2, solves] = rz
        window[_WINDOW_IMAGE_Y, solves] = image_y
        solve[solves] = k
        solves += near
        visits += near
    solve_listed_pairs(solves, pairs, config, bodies, params, lanes)
    return solves, visits


@kernel(inline="always")
def solve_listed_pairs(solves, pairs, config, bodies, params, lanes):
    """The pairs ``lanes.solve[:solves]`` of a ``records.PairWindow`` whose
    separations and images are in its columns, up to their contact
    geometry (the last three loops of ``solve_pair_window``): their axes,
    semi-axes and warm starts copied into the columns, the vector solve
    (``contact.spheroid_contact_window``), the scalar solve of the pairs it
    leaves, and the warm starts of all updated. The vector solve gets the
    count padded to whole vectors (``contact.pad_window``)."""
    window, result, outcome, solve = (lanes.columns, lanes.result, lanes.outcome,
                                      lanes.solve)
    first, partner, pair_lam = pairs.first, pairs.partner, pairs.lam
    axis = config.axis
    semi_major, semi_minor = bodies.semi_major, bodies.semi_minor
    tolerance = params.tolerance
    for m in range(solves):
        k = solve[m]
        i = np.uint64(first[k])
        j = np.uint64(partner[k])
        for d in range(3):
            window[WINDOW_AXIS_I + d, m] = axis[i, d]
            window[WINDOW_AXIS_J + d, m] = axis[j, d]
        window[WINDOW_SHAPE_I, m] = semi_major[i]
        window[WINDOW_SHAPE_I + 1, m] = semi_minor[i]
        window[WINDOW_SHAPE_J, m] = semi_major[j]
        window[WINDOW_SHAPE_J + 1, m] = semi_minor[j]
        window[WINDOW_LAM_START, m] = pair_lam[k]
    # the last vector filled: pairs past it would be solved one at a time
    spheroid_contact_window(window, pad_window(window, solves), tolerance, 1.0, result,
                            outcome)
    for m in range(solves):
        if outcome[m] == 0:
            k = solve[m]
            i = np.uint64(first[k])
            j = np.uint64(partner[k])
            (delta, gx, gy, gz, ax, ay, az, lam, iterations) = spheroid_contact(
                (window[WINDOW_SEPARATION, m], window[WINDOW_SEPARATION + 1, m],
                 window[WINDOW_SEPARATION + 2, m]), (axis[i, 0], axis[i, 1], axis[i, 2]),
                (axis[j, 0], axis[j, 1], axis[j, 2]), (semi_major[i], semi_minor[i]),
                (semi_major[j], semi_minor[j]), pair_lam[k], tolerance, 1.0)
            store_window_result(result, m, (delta, gx, gy, gz, ax, ay, az, lam))
            outcome[m] = iterations
    for m in range(solves):
        pair_lam[solve[m]] = result[WINDOW_RESULTS * m + 7]


@kernel(inline="always")
def window_geometry(lane, window, result, outcome):
    """The geometry of the ``lane``-th solved pair of a window of
    ``solve_pair_window`` (``lanes.columns``, ``lanes.result``,
    ``lanes.outcome``), as ``pair_contact`` returns it: ``(delta, grad_x,
    grad_y, grad_z, arm_x, arm_y, arm_z, rx, ry, rz, image_y,
    iterations)``. It takes the arrays, not the record: it runs per pair."""
    base = WINDOW_RESULTS * lane
    return (result[base], result[base + 1], result[base + 2], result[base + 3],
            result[base + 4], result[base + 5], result[base + 6],
            window[WINDOW_SEPARATION, lane], window[WINDOW_SEPARATION + 1, lane],
            window[WINDOW_SEPARATION + 2, lane], window[_WINDOW_IMAGE_Y, lane],
            outcome[lane])


@kernel(inline="always")
def add_contact_terms(i, j, terms, force, torque):
    """Add a contact's ``terms`` (``contact_force_torques``) to the totals of
    its two particles."""
    fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz = terms
    force[i, 0] += fx
    force[i, 1] += fy
    force[i, 2] += fz
    force[j, 0] -= fx
    force[j, 1] -= fy
    force[j, 2] -= fz
    torque[i, 0] += tix
    torque[i, 1] += tiy
    torque[i, 2] += tiz
    torque[j, 0] += tjx
    torque[j, 1] += tjy
    torque[j, 2] += tjz


@kernel(inline="always")
def own_spheroid_pairs(start, end, holds_crossing, pairs, config, bodies, params, scratch,
                       capped):
    """The pair pass of ``block_forces`` and ``chunk_forces`` for spheroids:
    the rows of particles ``start .. end - 1``, their own pairs evaluated and
    added to both members and, where ``holds_crossing`` (a constant: a block
    that ends below ``N``), the stored terms of their crossing pairs
    (partner from ``end`` on) to their first member, every pair at its place
    in increasing order (the same sums, bit for bit, as a pass pair by
    pair). Without ``holds_crossing`` (one block, the last block, a chunk of
    the pipelined step) every partner is an own one. Pairs go
    ``PAIR_WINDOW`` at a time through ``solve_pair_window``. Returns the
    solver iterations."""
    first, partner = pairs.first, pairs.partner
    pair_force, pair_torque_i = scratch.pair_force, scratch.pair_torque_i
    force, torque, vel, omega = config.force, config.torque, config.vel, config.omega
    shear_velocity = params.gammadot * params.box_length
    lanes = new_pair_window()
    window, result, outcome, visit = lanes.columns, lanes.result, lanes.outcome, lanes.visit
    iterations_total = 0
    rows_end = pairs.row_start[end]
    for window_start in range(pairs.row_start[start], rows_end, PAIR_WINDOW):
        _, visits = solve_pair_window(
            (window_start, min(window_start + PAIR_WINDOW, rows_end)), end,
            holds_crossing, pairs, config, bodies, params, scratch, lanes)
        lane = 0
        for m in range(visits):
            k = visit[m]
            i = np.uint64(first[k])
            j = np.uint64(partner[k])
            if holds_crossing and partner[k] >= end:
                force[i, 0] += pair_force[k, 0]
                force[i, 1] += pair_force[k, 1]
                force[i, 2] += pair_force[k, 2]
                torque[i, 0] += pair_torque_i[k, 0]
                torque[i, 1] += pair_torque_i[k, 1]
                torque[i, 2] += pair_torque_i[k, 2]
                continue
            geometry = window_geometry(lane, window, result, outcome)
            lane += 1
            iterations_total += geometry[11]
            if geometry[0] < 1.0:
                add_contact_terms(i, j, contact_force_torques(
                    i, j, geometry, vel, omega, shear_velocity, params, capped),
                    force, torque)
    return iterations_total


@kernel(inline="always")
def own_sphere_pairs(start, end, block_end, pairs, config, bodies, params, scratch,
                     capped):
    """The pair pass of ``block_forces`` and ``chunk_forces`` for spheres
    when ``scratch.sphere_windows`` (arguments as in ``own_spheroid_pairs``),
    ``SPHERE_WINDOW`` pairs at a time in two loops: the cheap test of every
    pair (``pair_separation``), without a branch, lists the pairs to visit
    (own pairs that may touch, with their separation and image, and
    crossing ones in contact, ``scratch.touching``); then the listed pairs
    are added in increasing order, own ones by the closed form
    (``contact.sphere_contact``) from the stored separation, crossing ones
    by their stored terms. The same sums, bit for bit, as the pass pair by
    pair. Returns 0 (no solver iterations).

    Why: in the pass pair by pair, the branch on whether a pair is near
    waits for the partner's position, and it is a coin toss. When that load
    misses the cache, a mispredicted branch throws away the work begun past
    it, so the misses of successive pairs come one after the other; the
    branch-free test has the loads of many pairs in flight at once. With a
    step's data in the L2 cache the extra loop costs more than it saves
    (``system.SPHERE_WINDOW_MIN_N``; docs/performance.md, "Spheres in
    windows"). Here a contact's additions may go through
    ``add_contact_terms`` (measured: no slower), unlike in ``chunk_forces``'s
    pass pair by pair; the stored terms of a crossing pair may not: the same
    six additions in an inline helper, as in ``own_spheroid_pairs``, took
    the whole gain away (``N = 65536``, one thread, where no pair crosses:
    1.00 and 0.99 against 1.24 for the tree before, tests/tree_ab_bench.py)."""
    first, partner, touching = pairs.first, pairs.partner, scratch.touching
    pair_force, pair_torque_i = scratch.pair_force, scratch.pair_torque_i
    force, torque, vel, omega = config.force, config.torque, config.vel, config.omega
    pos, axis, offset = config.pos, config.axis, config.offset
    semi_major, semi_minor = bodies.semi_major, bodies.semi_minor
    box_length = params.box_length
    shear_velocity = params.gammadot * params.box_length
    # rows: the separation r_j - r_i, then image_y
    separation = np.empty((4, SPHERE_WINDOW))
    visit = np.empty(SPHERE_WINDOW, dtype=np.int64)
    rows_end = pairs.row_start[end]
    for window_start in range(pairs.row_start[start], rows_end, SPHERE_WINDOW):
        visits = 0
        for k in range(window_start, min(window_start + SPHERE_WINDOW, rows_end)):
            own = partner[k] < block_end
            rx, ry, rz, image_y, near = pair_separation(k, first, partner, pos, axis,
                                                        semi_major, semi_minor,
                                                        box_length, offset, False)
            # Written at the next free column whatever the test says; kept
            # (the column advances) for a pair to visit.
            separation[0, visits] = rx
            separation[1, visits] = ry
            separation[2, visits] = rz
            separation[3, visits] = image_y
            visit[visits] = k
            visits += (own & near) | ((not own) & touching[k])
        for m in range(visits):
            k = visit[m]
            i = np.uint64(first[k])
            j = np.uint64(partner[k])
            if partner[k] >= block_end:
                force[i, 0] += pair_force[k, 0]
                force[i, 1] += pair_force[k, 1]
                force[i, 2] += pair_force[k, 2]
                torque[i, 0] += pair_torque_i[k, 0]
                torque[i, 1] += pair_torque_i[k, 1]
                torque[i, 2] += pair_torque_i[k, 2]
                continue
            rx = separation[0, m]
            ry = separation[1, m]
            rz = separation[2, m]
            delta, gx, gy, gz, ax, ay, az = sphere_contact((rx, ry, rz), semi_major[i],
                                                           semi_major[j])
            if delta < 1.0:
                geometry = (delta, gx, gy, gz, ax, ay, az, rx, ry, rz,
                            separation[3, m], 0)
                add_contact_terms(i, j, contact_force_torques(
                    i, j, geometry, vel, omega, shear_velocity, params, capped), force,
                    torque)
    return 0


@kernel(noinline=True, error_model="numpy")
def crossing_row_spheroid_pairs(start, end, pairs, config, bodies, params, scratch, capped):
    """``own_spheroid_pairs`` of a block whose rows hold crossing pairs (it
    ends below ``N``), compiled on its own: a second copy of the pass
    inside ``block_forces`` ran one block 3 % slower (tests/tree_ab_bench.py)."""
    return own_spheroid_pairs(start, end, True, pairs, config, bodies, params, scratch, capped)


@kernel(noinline=True, error_model="numpy")
def block_forces(block, pairs, config, bodies, params, scratch, spheroid, capped):
    """Totals of the particles of block ``block`` of ``scratch.bounds`` (see
    the comment above), into ``config.force`` and ``config.torque``: the
    terms of crossing pairs (stored, or for spheres pair by pair computed
    here), and a serial pass over the block's own pairs (for spheroids
    ``own_spheroid_pairs``). Returns the solver iterations of that pass."""
    first, partner, col_start, col_pair = (pairs.first, pairs.partner, pairs.col_start,
                                           pairs.col_pair)
    touching = scratch.touching
    pair_force, pair_torque_i, pair_torque_j = (scratch.pair_force, scratch.pair_torque_i,
                                                scratch.pair_torque_j)
    force, torque = config.force, config.torque
    pos, vel, omega, axis, offset = (config.pos, config.vel, config.omega, config.axis,
                                     config.offset)
    semi_major, semi_minor, pair_lam = bodies.semi_major, bodies.semi_minor, pairs.lam
    # The bounds are read here, not passed in as two integers: that made
    # numba's code for the pair loop much slower (docs/performance.md).
    start = scratch.bounds[block]
    end = scratch.bounds[block + 1]
    shear_velocity = params.gammadot * params.box_length
    # spheres pair by pair compute their crossing pairs here (see above)
    computed = not (spheroid or scratch.sphere_windows)
    for p in range(start, end):
        fx = fy = fz = 0.0
        tx = ty = tz = 0.0
        for m in range(col_start[p], col_start[p + 1]):
            k = col_pair[m]
            if first[k] >= start:
                break  # ascending k: the rest come from this block's rows
            if computed:
                geometry = pair_contact(k, first, partner, pos, axis, semi_major,
                                        semi_minor, pair_lam, params, offset, False)
                if geometry[0] < 1.0:
                    terms = contact_force_torques(np.uint64(first[k]), np.uint64(p),
                                                  geometry, vel, omega,
                                                  shear_velocity, params, capped)
                    fx -= terms[0]
                    fy -= terms[1]
                    fz -= terms[2]
                    tx += terms[6]
                    ty += terms[7]
                    tz += terms[8]
            elif touching[k]:
                fx -= pair_force[k, 0]
                fy -= pair_force[k, 1]
                fz -= pair_force[k, 2]
                tx += pair_torque_j[k, 0]
                ty += pair_torque_j[k, 1]
                tz += pair_torque_j[k, 2]
        force[p, 0] = fx
        force[p, 1] = fy
        force[p, 2] = fz
        torque[p, 0] = tx
        torque[p, 1] = ty
        torque[p, 2] = tz
    if spheroid:
        if end < pos.shape[0]:
            return crossing_row_spheroid_pairs(start, end, pairs, config, bodies, params,
                                               scratch, capped)
        return own_spheroid_pairs(start, end, False, pairs, config, bodies, params, scratch,
                                  capped)
    if scratch.sphere_windows:
        return own_sphere_pairs(start, end, end, pairs, config, bodies, params, scratch,
                                capped)
    for k in range(pairs.row_start[start], pairs.row_start[end]):
        i = np.uint64(first[k])
        j = np.uint64(partner[k])
        # Two calls of the contact, not one before a branch on the block:
        # that form ran one thread 6-9 % slower (tests/tree_ab_bench.py).
        if partner[k] >= end:
            # a crossing pair: its other member's block adds its half
            geometry = pair_contact(k, first, partner, pos, axis, semi_major, semi_minor,
                                    pair_lam, params, offset, False)
            if geometry[0] < 1.0:
                terms = contact_force_torques(i, j, geometry, vel, omega, shear_velocity,
                                              params, capped)
                force[i, 0] += terms[0]
                force[i, 1] += terms[1]
                force[i, 2] += terms[2]
                torque[i, 0] += terms[3]
                torque[i, 1] += terms[4]
                torque[i, 2] += terms[5]
            continue
        geometry = pair_contact(k, first, partner, pos, axis, semi_major, semi_minor,
                                pair_lam, params, offset, False)
        if geometry[0] < 1.0:
            add_contact_terms(i, j, contact_force_torques(
                i, j, geometry, vel, omega, shear_velocity, params, capped), force, torque)
    return 0


@kernel(noinline=True)
def chunk_forces(chunk, pairs, config, bodies, params, scratch, spheroid, capped):
    """The rows of chunk ``chunk`` of ``scratch.bounds`` in the pipelined step
    (``engine.integrate``: one block for all particles, so no pair crosses):
    every pair evaluated in place, in increasing order, and added to the
    totals of both members, which the step has set to zero beforehand
    (``zero_totals``). Returns the solver iterations.

    For spheres the loop is ``block_forces``'s without the crossing pairs,
    its additions written out again on purpose: the shared forms tried (one
    inline pass for both with the block end as an argument, or the additions
    in an inline helper, ``add_contact_terms``) made numba's code for this
    loop 1.5-4x slower (docs/performance.md, "Large N"; with the helper,
    spheres at ``N = 8192``: 1.70e6 against 6.52e6 particle-steps/s, while
    the spheroid passes and ``block_forces`` lose nothing by it)."""
    first, partner = pairs.first, pairs.partner
    force, torque = config.force, config.torque
    pos, vel, omega, axis, offset = (config.pos, config.vel, config.omega, config.axis,
                                     config.offset)
    semi_major, semi_minor, pair_lam = bodies.semi_major, bodies.semi_minor, pairs.lam
    start = scratch.bounds[chunk]
    end = scratch.bounds[chunk + 1]
    if spheroid:
        return own_spheroid_pairs(start, end, False, pairs, config, bodies, params, scratch,
                                  capped)
    if scratch.sphere_windows:
        return own_sphere_pairs(start, end, pos.shape[0], pairs, config, bodies, params,
                                scratch, capped)
    shear_velocity = params.gammadot * params.box_length
    iterations_total = 0
    for k in range(pairs.row_start[start], pairs.row_start[end]):
        i = np.uint64(first[k])
        j = np.uint64(partner[k])
        geometry = pair_contact(k, first, partner, pos, axis, semi_major, semi_minor,
                                pair_lam, params, offset, spheroid)
        iterations_total += geometry[11]
        if geometry[0] < 1.0:
            fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz = contact_force_torques(
                i, j, geometry, vel, omega, shear_velocity, params, capped)
            force[i, 0] += fx
            force[i, 1] += fy
            force[i, 2] += fz
            force[j, 0] -= fx
            force[j, 1] -= fy
            force[j, 2] -= fz
            torque[i, 0] += tix
            torque[i, 1] += tiy
            torque[i, 2] += tiz
            torque[j, 0] += tjx
            torque[j, 1] += tjy
            torque[j, 2] += tjz
    return iterations_total


@kernel(inline="always")
def zero_totals(chunk, bounds, force, torque):
    """``force`` and ``torque`` of the particles of chunk ``chunk`` of
    ``bounds`` set to zero."""
    for p in range(bounds[chunk], bounds[chunk + 1]):
        for d in range(3):
            force[p, d] = 0.0
            torque[p, d] = 0.0


@kernel(parallel=True)
def sum_pair_forces(pairs, config, bodies, params, scratch, spheroid, capped):
    """Forces and torques on every particle (into ``config.force`` and
    ``config.torque``), one block of ``scratch.bounds`` per parallel task, after
    ``cross_block_pair_forces`` with the same ``scratch``. Returns the solver
    iterations of the pairs within blocks."""
    iterations = 0
    for task in nb.prange(scratch.bounds.shape[0] - 1):
        # The loop index is an int64 where numba types this kernel and a
        # uint64 in the parallel loop's body, which numba types again: a
        # callee given the raw index is compiled twice, once for each. The
        # callee is compiled for the uint64, with the loop body's error model
        # (engine.jit), as numba compiled the copy that ran before.
        block = np.uint64(task)
        iterations += block_forces(block, pairs, config, bodies, params, scratch,
                                   spheroid, capped)
    return iterations


@kernel
def elastic_energy(pairs, config, bodies, params, spheroid):
    """Total elastic energy ``sum_contacts k_e (1 - delta)^2 / 2`` and the
    number of contacts (updates ``pairs.lam``: pass a copy)."""
    spheroid = literally(spheroid)
    k_e = params.k_e
    first, partner, pair_lam = pairs.first, pairs.partner, pairs.lam
    pos, axis, offset = config.pos, config.axis, config.offset
    semi_major, semi_minor = bodies.semi_major, bodies.semi_minor
    energy = 0.0
    contacts = 0
    for k in range(first.shape[0]):
        delta = pair_contact(k, first, partner, pos, axis, semi_major, semi_minor, pair_lam,
                             params, offset, spheroid)[0]
        if delta < 1.0:
            energy += 0.5 * k_e * (1.0 - delta) ** 2
            contacts += 1
    return energy, contacts
