"""Verlet neighbour list built from a cell list under Lees–Edwards shear.

A pair ``(i, j)``, ``i < j``, is listed when its bounding spheres (radius =
semi-major axis) come within ``skin`` of each other:
``|r_ij| < a_i + a_j + skin``. Only listed pairs are ever tested for contact,
and only those whose bounding spheres overlap are passed to the contact solver.

The list is stored as a half list in CSR form (``row_start[i] ..
row_start[i+1]`` indexes the partners ``j > i`` of ``i``, sorted), plus the
transposed index (the pairs in which ``i`` is the second member), so that the
per-particle sums of pair forces run in a fixed order: results do not depend
on the number of threads.

Rebuild criterion (see ``needs_rebuild``): between rebuilds the separation of a
pair changes by ``u_j - u_i + dgamma (r_ij^0)_y x`` where ``u`` is each
particle's displacement minus the affine shift ``dgamma y^0 x`` since the
build. The affine part stretches no separation by less than the smallest
singular value ``s(dgamma) = sqrt(1 + dgamma^2/4) - dgamma/2`` of the shear, so
no unlisted pair can touch while
``2 max|u| < s(dgamma) (c + skin) - c`` with ``c`` the largest
``a_i + a_j``.

Tests: ``tests/test_neighbours.py`` (equality with brute force after large
strains, the rebuild criterion never misses a contact).
"""
import numpy as np

from collections import namedtuple

from .box import minimum_image
from .jit import kernel

#: The cell list of ``build_pair_list``: ``cells`` per edge of width
#: ``cell_width`` (d_s); the particles of cell ``c`` (index ``(cx cells + cy)
#: cells + cz``) are ``cell_members[cell_start[c] .. cell_start[c+1] - 1]``.
CellGrid = namedtuple("CellGrid", "cells cell_width cell_start cell_members")


@kernel(inline="always")
def _in_reach(i, j, pos, bounding_radius, skin, box_length, offset):
    """Whether the bounding spheres of ``i`` and ``j`` come within ``skin``."""
    rx, ry, rz, _ = minimum_image(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1],
                                  pos[j, 2], box_length, offset)
    reach = bounding_radius[i] + bounding_radius[j] + skin
    return rx * rx + ry * ry + rz * rz < reach * reach


@kernel
def _cell_of(coordinate, cell_width, cells):
    c = int(coordinate / cell_width)
    if c >= cells:
        c = cells - 1
    if c < 0:
        c = 0
    return c


@kernel
def _candidate_partners(i, pos, bounding_radius, skin, box_length, offset, grid, out):
    """Write the partners ``j > i`` of ``i`` found through the cell list
    ``grid`` (a ``CellGrid``) into ``out``; return how many. Cells in the
    ``y`` layer across the sheared boundary are searched around
    ``x_i -/+ offset`` (the images there are displaced by the offset)."""
    cells, cell_width = grid.cells, grid.cell_width
    cell_start, cell_members = grid.cell_start, grid.cell_members
    count = 0
    xi = pos[i, 0]
    cy0 = _cell_of(pos[i, 1], cell_width, cells)
    cz0 = _cell_of(pos[i, 2], cell_width, cells)
    for dcy in range(-1, 2):
        cy = cy0 + dcy
        x_search = xi
        if cy < 0:
            cy += cells
            x_search = xi + offset
        elif cy >= cells:
            cy -= cells
            x_search = xi - offset
        x_search -= box_length * np.floor(x_search / box_length)
        cx0 = _cell_of(x_search, cell_width, cells)
        for dcz in range(-1, 2):
            cz = _wrap_cell(cz0 + dcz, cells)
            for dcx in range(-1, 2):
                cx = _wrap_cell(cx0 + dcx, cells)
                cell = (cx * cells + cy) * cells + cz
                # A cell's members are in increasing order: those above i
                # are the cell's last ones.
                end = cell_start[cell + 1]
                # Without a branch: whether a candidate is kept is a coin toss
                # that a branch would mispredict about every other time; a
                # dropped one is overwritten by the next (``out`` has room
                # for every particle).
                for m in range(_first_above(cell_members, cell_start[cell], end, i), end):
                    j = cell_members[m]
                    out[count] = j
                    count += _in_reach(i, j, pos, bounding_radius, skin, box_length, offset)
    return count


@kernel(inline="always")
def _wrap_cell(c, cells):
    """``c`` in ``-1 .. cells`` taken periodically into ``0 .. cells - 1``
    (a comparison where ``%`` would divide)."""
    if c < 0:
        return c + cells
    if c >= cells:
        return c - cells
    return c


@kernel(inline="always")
def _first_above(values, start, end, i):
    """The first index ``m`` of ``values[start:end]`` (increasing) with
    ``values[m] > i`` (``end`` if none), by bisection."""
    while start < end:
        middle = (start + end) >> 1
        if values[middle] > i:
            end = middle
        else:
            start = middle + 1
    return start


@kernel(inline="always")
def _sort_row(keys, carried, start, end):
    """Sort ``keys[start:end]`` in place, increasingly, moving
    ``carried[start:end]`` along (insertion sort: a row holds a few tens of
    partners at most, and no copy is made). ``carried`` may be ``keys``
    itself, to sort the keys alone: each element is read before it moves."""
    for a in range(start + 1, end):
        key = keys[a]
        carried_value = carried[a]
        b = a - 1
        while b >= start and keys[b] > key:
            keys[b + 1] = keys[b]
            carried[b + 1] = carried[b]
            b -= 1
        keys[b + 1] = key
        carried[b + 1] = carried_value


@kernel
def _all_partners(i, pos, bounding_radius, skin, box_length, offset, out):
    """Brute-force partners ``j > i`` of ``i`` (the reference, and the search
    for boxes too small for a 3x3x3 cell grid)."""
    count = 0
    for j in range(i + 1, pos.shape[0]):
        if _in_reach(i, j, pos, bounding_radius, skin, box_length, offset):
            out[count] = j
            count += 1
    return count


@kernel
def build_pair_list(pos, bounding_radius, skin, box_length, offset, brute_force):
    """Half Verlet list of all pairs with ``|r_ij| < a_i + a_j + skin``.

    ``pos`` must be wrapped into the box. Returns ``(row_start, partner)``:
    the partners of ``i`` are ``partner[row_start[i]:row_start[i+1]]``, all
    ``> i`` and sorted.
    """
    n = pos.shape[0]
    reach_max = 2.0 * bounding_radius.max() + skin
    cells = int(box_length / reach_max)
    use_cells = (not brute_force) and cells >= 3
    cell_width = box_length / cells if use_cells else box_length
    if use_cells:
        cell_count = cells * cells * cells
        cell_of_particle = np.empty(n, dtype=np.int64)
        counts = np.zeros(cell_count + 1, dtype=np.int64)
        for i in range(n):
            c = (_cell_of(pos[i, 0], cell_width, cells) * cells
                 + _cell_of(pos[i, 1], cell_width, cells)) * cells \
                + _cell_of(pos[i, 2], cell_width, cells)
            cell_of_particle[i] = c
            counts[c + 1] += 1
        cell_start = np.cumsum(counts)
        fill = cell_start[:-1].copy()
        cell_members = np.empty(n, dtype=np.int64)
        for i in range(n):
            c = cell_of_particle[i]
            cell_members[fill[c]] = i
            fill[c] += 1
    else:
        cell_start = np.zeros(1, dtype=np.int64)
        cell_members = np.zeros(1, dtype=np.int64)

    row_start = np.zeros(n + 1, dtype=np.int64)
    capacity = 64 * n
    partner = np.empty(capacity, dtype=np.int64)
    scratch = np.empty(n, dtype=np.int64)
    grid = CellGrid(cells, cell_width, cell_start, cell_members)
    total = 0
    for i in range(n):
        if use_cells:
            count = _candidate_partners(i, pos, bounding_radius, skin, box_length, offset,
                                        grid, scratch)
        else:
            count = _all_partners(i, pos, bounding_radius, skin, box_length, offset,
                                  scratch)
        if total + count > capacity:
            capacity = 2 * (total + count)
            grown = np.empty(capacity, dtype=np.int64)
            grown[:total] = partner[:total]
            partner = grown
        partner[total:total + count] = scratch[:count]
        _sort_row(partner, partner, total, total + count)
        total += count
        row_start[i + 1] = total
    return row_start, partner[:total].copy()


@kernel
def transpose_pairs(row_start, partner, n):
    """For each particle, the indices of the pairs in which it is the second
    member (``j``), in increasing pair order. Returns ``(col_start, col_pair)``
    and ``first`` (the first member of every pair)."""
    npairs = partner.shape[0]
    first = np.empty(npairs, dtype=np.int64)
    counts = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        for k in range(row_start[i], row_start[i + 1]):
            first[k] = i
            counts[partner[k] + 1] += 1
    col_start = np.cumsum(counts)
    fill = col_start[:-1].copy()
    col_pair = np.empty(npairs, dtype=np.int64)
    for k in range(npairs):
        j = partner[k]
        col_pair[fill[j]] = k
        fill[j] += 1
    return col_start, col_pair, first


@kernel
def carry_over(old_row_start, old_partner, old_values, new_row_start, new_partner,
               default_values):
    """Per-pair values (the warm-start ``lam*``) from the old list to the new:
    pairs present in both keep their value, new pairs take the default."""
    out = default_values.copy()
    n = new_row_start.shape[0] - 1
    for i in range(n):
        a = old_row_start[i]
        a_end = old_row_start[i + 1]
        for k in range(new_row_start[i], new_row_start[i + 1]):
            j = new_partner[k]
            while a < a_end and old_partner[a] < j:
                a += 1
            if a < a_end and old_partner[a] == j:
                out[k] = old_values[a]
    return out


@kernel(inline="always")
def nonaffine_displacement_squared(i, pos, reference_pos, strain_since_build):
    """``|r_i - r_i^0 - dgamma y_i^0 x|^2`` over unwrapped positions."""
    dx = pos[i, 0] - reference_pos[i, 0] - strain_since_build * reference_pos[i, 1]
    dy = pos[i, 1] - reference_pos[i, 1]
    dz = pos[i, 2] - reference_pos[i, 2]
    return dx * dx + dy * dy + dz * dz


@kernel
def max_nonaffine_displacement(pos, reference_pos, strain_since_build):
    """``max_i |r_i - r_i^0 - dgamma y_i^0 x|`` over unwrapped positions."""
    largest = 0.0
    for i in range(pos.shape[0]):
        largest = max(largest, nonaffine_displacement_squared(i, pos, reference_pos,
                                                              strain_since_build))
    return np.sqrt(largest)


@kernel(inline="always")
def needs_rebuild(max_displacement, strain_since_build, largest_reach, skin, margin):
    """True once an unlisted pair could come within contact range (module
    docstring); ``margin`` covers the predictor's excursion inside a step."""
    s = np.sqrt(1.0 + 0.25 * strain_since_build * strain_since_build) \
        - 0.5 * strain_since_build
    return 2.0 * max_displacement + margin >= s * (largest_reach + skin) - largest_reach


# -- Numbering particles along space -------------------------------------------
#
# The force pass sweeps the pair list in the order of the particles' numbers,
# and reaches each partner ``j > i`` of a particle through its number. When
# neighbours have nearby numbers, the partners' data are still in cache from
# the rows just before; when they do not, every partner costs a miss. At
# N = 1024 everything fits in the core's L2 cache and the numbering matters
# little; at N = 65536 a scrambled numbering costs about twice the time
# (docs/performance.md, "Numbering anew at rebuilds"). The start is numbered
# along space (``prepare.random_state``); a long run scrambles that numbering
# by non-affine motion, so ``System`` numbers the particles anew at neighbour
# rebuilds from ``system.RENUMBER_MIN_N`` particles on (``species_order``,
# ``renumber_pairs``; tests/test_neighbours.py), in the folded order that the
# pipelined step of ``engine.integrate`` needs.

#: Thickness (in d_s) of the y and z slabs of ``spatial_order``.
ORDER_SLAB = 2.0


def spatial_order(pos, box_length, folded=False):
    """Indices that order positions by slab in ``y`` (the gradient
    direction), then by slab in ``z``, then by ``x``; ``pos`` wrapped into
    the box.

    Particles that are neighbours then sit close in memory, which keeps the
    force loops in cache for large ``N``. Ordering by ``y`` first keeps that
    locality under shear: the flow carries particles along ``x`` but they
    leave their ``y`` slab only by slow non-affine motion; and the threads'
    blocks of consecutive numbers (``forces.block_plan``) are then slabs in
    ``y`` with few pairs between them.

    With ``folded`` the slabs are taken in the order ``0, S-1, 1, S-2, ...``
    (``fold_slabs``), in ``y`` and within each ``y`` slab in ``z``: slabs
    that touch across a periodic boundary then get nearby numbers too, and
    every listed pair joins numbers at most about two ``y`` slabs apart,
    where the plain order puts the pairs across the ``y`` boundary ``N``
    numbers apart. The pipelined step needs that (``engine.integrate``).
    """
    slabs = max(1, int(box_length / ORDER_SLAB))
    width = box_length / slabs
    slab_y = np.floor(pos[:, 1] / width)
    slab_z = np.floor(pos[:, 2] / width)
    if folded:
        slab_y = fold_slabs(slab_y, slabs)
        slab_z = fold_slabs(slab_z, slabs)
    return np.lexsort((pos[:, 0], slab_z, slab_y))


def fold_slabs(slab, slabs):
    """Rank of each slab index (``0 .. slabs - 1``; a coordinate at the
    box edge may give ``slabs``, taken as the last) in the folded order
    ``0, slabs - 1, 1, slabs - 2, ...``: slab ``s`` comes ``2 s``-th in the
    first half and ``2 (slabs - 1 - s) + 1``-th in the second, so that
    neighbouring slabs, the first and the last included, are at most two
    places apart."""
    slab = np.clip(slab, 0, slabs - 1)
    return np.where(slab < (slabs + 1) // 2, 2 * slab, 2 * (slabs - 1 - slab) + 1)


def species_order(pos, box_length):
    """A renumbering along space that keeps every particle's parity.

    Returns ``order`` (int64, ``(N,)``): new particle ``m`` is old particle
    ``order[m]``. The even (small) and the odd (big) particles are each
    taken in the folded ``spatial_order`` and interleaved, so that even numbers stay
    small particles and odd ones big (``Particles``): the per-particle
    constants do not move. Neighbours end up within a few tens of numbers of
    each other plus the drift between the two species' counts along the
    order (``O(sqrt N)``).
    """
    by_space = spatial_order(pos, box_length, folded=True)
    order = np.empty(pos.shape[0], dtype=np.int64)
    order[0::2] = by_space[by_space % 2 == 0]
    order[1::2] = by_space[by_space % 2 == 1]
    return order


@kernel
def renumber_pairs(row_start, partner, lam, order):
    """The pair list ``(row_start, partner)`` with its warm starts ``lam``
    after the renumbering ``order`` (``species_order``: new ``m`` is old
    ``order[m]``). Returns ``(row_start, partner, lam)`` in the new numbers,
    rows sorted as ``build_pair_list`` sorts them.

    A pair whose members swap roles (the old second member has the smaller
    new number) takes ``1 - lam``: the Perram–Wertheim function of the
    pair ``(B, A)`` at ``lam`` is that of ``(A, B)`` at ``1 - lam``
    (docs/model.md, section 3)."""
    n = row_start.shape[0] - 1
    pairs = partner.shape[0]
    new_number = np.empty(n, dtype=np.int64)
    for m in range(n):
        new_number[order[m]] = m
    # Each pair goes to the row of its lower new number (a counting sort by
    # row); the rows are then sorted by partner. A pair appears once, so
    # this is the order of a lexicographic sort by (row, partner).
    new_row_start = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        a = new_number[i]
        for k in range(row_start[i], row_start[i + 1]):
            new_row_start[min(a, new_number[partner[k]]) + 1] += 1
    for i in range(n):
        new_row_start[i + 1] += new_row_start[i]
    fill = new_row_start[:-1].copy()
    new_partner = np.empty(pairs, dtype=np.int64)
    new_lam = np.empty(pairs)
    for i in range(n):
        a = new_number[i]
        for k in range(row_start[i], row_start[i + 1]):
            b = new_number[partner[k]]
            row = min(a, b)
            place = fill[row]
            fill[row] += 1
            new_partner[place] = max(a, b)
            new_lam[place] = 1.0 - lam[k] if a > b else lam[k]
    for i in range(n):
        _sort_row(new_partner, new_lam, new_row_start[i], new_row_start[i + 1])
    return new_row_start, new_partner, new_lam
