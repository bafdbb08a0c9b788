"""The compiled functions of :mod:`studio.sim.compiled_sweep` (numba: BSD-2-Clause), at module level so that
numba caches their machine code on disk; imported only when the first sweep runs (numba: 0.3 s to import).

``clear`` is the bound test of :class:`~studio.sim.compiled_sweep.Bounds` on the geom frames ``xpos``
(ngeom, 3) and ``xmat`` (ngeom, 9): True when no arm geom can be within the margin of a touchable geom.
``sweep`` is the loop of :meth:`~studio.sim.compiled_sweep.CompiledSweep.run`.
"""

import numba


@numba.njit(cache=True, nogil=True)
def boxes_apart(xpos, xmat, a, abox, o, obox, m):
    """Whether a separating axis (a face normal of either) holds geoms a and o's boxes (their
    ``geom_aabb``) farther apart than m."""
    d = (0.0, 0.0, 0.0)  # from o's box centre to a's, in the world
    for r in range(3):
        shift = xpos[a, r] - xpos[o, r]
        for k in range(3):
            shift += xmat[a, 3 * r + k] * abox[k] - xmat[o, 3 * r + k] * obox[k]
        d = (d[1], d[2], shift)
    for first, second, fbox, sbox in ((o, a, obox, abox), (a, o, abox, obox)):
        for j in range(3):
            gap = 0.0
            for r in range(3):
                gap += d[r] * xmat[first, 3 * r + j]
            gap = abs(gap) - fbox[3 + j]
            for k in range(3):
                cosine = 0.0
                for r in range(3):
                    cosine += xmat[first, 3 * r + j] * xmat[second, 3 * r + k]
                gap -= sbox[3 + k] * abs(cosine)
            if gap > m:
                return True
    return False


@numba.njit(cache=True, nogil=True)
def clear(xpos, xmat, arm, arm_box, arm_radius, touchable, kind, box, radius, margin):
    m = margin[0]
    for i in range(len(arm)):
        a = arm[i]
        r = arm_radius[i] + m
        for p in range(len(touchable)):
            o = touchable[p]
            if kind[p] == 2:
                return False
            s0, s1, s2 = xpos[a, 0] - xpos[o, 0], xpos[a, 1] - xpos[o, 1], xpos[a, 2] - xpos[o, 2]
            if kind[p] == 0:  # the half-space under the plane (its normal: the frame's z)
                if s0 * xmat[o, 2] + s1 * xmat[o, 5] + s2 * xmat[o, 8] <= r:
                    return False
                continue
            if s0 * s0 + s1 * s1 + s2 * s2 > (r + radius[p]) ** 2:
                continue  # the bounding spheres are apart
            outside = 0.0  # the bounding sphere against o's box, in o's frame
            for k in range(3):
                local = s0 * xmat[o, k] + s1 * xmat[o, 3 + k] + s2 * xmat[o, 6 + k] - box[p, k]
                excess = abs(local) - box[p, 3 + k]
                if excess > 0.0:
                    outside += excess * excess
            if outside > r * r:
                continue
            if not boxes_apart(xpos, xmat, a, arm_box[i], o, box[p], m):
                return False
    return True


@numba.njit(cache=True, nogil=True)
def sweep(kinematics, collision, model, data, qpos, first, rows, test, start, part, parts, site, ncon,
          hands, found, xpos, xmat, arm, arm_box, arm_radius, touchable, kind, box, radius,
          margin):  # fmt: skip
    n = rows.shape[2]
    for i in range(part, rows.shape[1], parts):
        found[i] = -1
        for j in range(start[i], rows.shape[0]):
            for k in range(n):
                qpos[first + k] = rows[j, i, k]
            kinematics(model, data)
            if test[j] and not clear(xpos, xmat, arm, arm_box, arm_radius, touchable, kind, box,
                                     radius, margin):  # fmt: skip
                collision(model, data)
                if ncon[0] > 0:
                    found[i] = j
                    break
            for k in range(3):
                hands[j, i, k] = site[k]
