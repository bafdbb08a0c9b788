"""The compiled functions of :mod:`studio.sim.compiled_sweep` (numba: BSD-2-Clause), at module level so that
numba caches their machine code on disk; imported only when the first sweep runs (numba: 0.3 s to import).

``clear`` is the bound test of :class:`~studio.sim.compiled_sweep.Bounds` on the arm geoms' frames ``axpos``
(ngeom, 3), ``axmat`` (ngeom, 9) and the touchable geoms' ``oxpos``, ``oxmat``: True when no arm geom can be
within the margin of a touchable geom. ``sweep`` is the loop of
:meth:`~studio.sim.compiled_sweep.CompiledSweep.run`; its bound test gives ``clear``'s answer at each posture
but tests again only the pairs that the arm geom's motion since its last full test can have brought within
reach (:data:`REACH`). The functions called once a
posture are compiled without numba's reference counting (``_nrt=False``: they allocate nothing), which
would otherwise cost more than their work at each call.
"""

import math

import numba
import numpy as np

REACH = 0.03
"""How far [m] an arm geom may move from where its pairs were last all tested before they are all tested
again; meanwhile the pairs that were farther apart than this are not tested."""
PARALLEL = 1e-10
"""sin^2 of the angle between two edges below which their cross product is not used as an axis (MuJoCo's own
box-box test drops fewer: 1e-16)."""


@numba.njit(cache=True, nogil=True, _nrt=False)
def boxes_apart(axpos, axmat, a, arm_box, i, oxpos, oxmat, o, box, p, m, scratch):
    """Whether one of the 15 separating axes of two boxes (the face normals of each, the cross products of
    their edges) holds arm geom a's box ``arm_box[i]`` and touchable geom o's box ``box[p]`` (their
    ``geom_aabb``) farther apart than m. MuJoCo's box-box test finds no contact then (it tries the same
    axes). ``scratch`` (12,): o's box centre to a's in o's frame, then a's axes in o's frame (rows of o)."""
    for u in range(3):
        value = 0.0
        for r in range(3):
            shift = axpos[a, r] - oxpos[o, r]
            for k in range(3):
                shift += axmat[a, 3 * r + k] * arm_box[i, k] - oxmat[o, 3 * r + k] * box[p, k]
            value += oxmat[o, 3 * r + u] * shift
        scratch[u] = value
        for k in range(3):
            cosine = 0.0
            for r in range(3):
                cosine += oxmat[o, 3 * r + u] * axmat[a, 3 * r + k]
            scratch[3 + 3 * u + k] = cosine
    for u in range(3):  # the face normals of o
        gap = abs(scratch[u]) - box[p, 3 + u]
        for k in range(3):
            gap -= arm_box[i, 3 + k] * abs(scratch[3 + 3 * u + k])
        if gap > m:
            return True
    for k in range(3):  # the face normals of a
        along, gap = 0.0, -arm_box[i, 3 + k]
        for u in range(3):
            along += scratch[3 + 3 * u + k] * scratch[u]
            gap -= box[p, 3 + u] * abs(scratch[3 + 3 * u + k])
        if abs(along) + gap > m:
            return True
    for u in range(3):  # o's edge u crossed with a's edge j: (0, -rot[u2, j], rot[u1, j]) in o's frame
        u1, u2 = (u + 1) % 3, (u + 2) % 3
        for j in range(3):
            x1, x2 = -scratch[3 + 3 * u2 + j], scratch[3 + 3 * u1 + j]
            norm2 = x1 * x1 + x2 * x2
            if norm2 < PARALLEL:
                continue
            gap = abs(x1 * scratch[u1] + x2 * scratch[u2]) - box[p, 3 + u1] * abs(x1)
            gap -= box[p, 3 + u2] * abs(x2)
            for k in range(3):
                gap -= arm_box[i, 3 + k] * abs(x1 * scratch[3 + 3 * u1 + k] + x2 * scratch[3 + 3 * u2 + k])
            if gap > m * math.sqrt(norm2):
                return True
    return False


@numba.njit(cache=True, nogil=True, _nrt=False)
def clear_near(axpos, axmat, oxpos, oxmat, reference, near, count, scratch, arm, arm_box, arm_radius,
               touchable, kind, box, radius, margin):  # fmt: skip
    """:func:`clear`, testing only arm geom i's pairs ``near[i, :count[i]]``: those not apart by
    :data:`REACH` when the geom's centre was at ``reference[i]``, as long as it stays within :data:`REACH`
    of it (the others are still apart: each bound below changes by no more than the centre moves); else
    the near pairs are found again, from where it is now. ``count[i]`` < 0: no reference yet. ``scratch``:
    (12,) for :func:`boxes_apart`."""
    m = margin[0]
    for i in range(len(arm)):
        a, r = arm[i], arm_radius[i] + m
        moved = 0.0
        for k in range(3):
            moved += (axpos[a, k] - reference[i, k]) ** 2
        by = 0.0
        if count[i] < 0 or moved >= REACH * REACH:  # find the near pairs
            count[i], by = 0, REACH
            for k in range(3):
                reference[i, k] = axpos[a, k]
        listed = count[i] if by == 0.0 else len(touchable)
        for q in range(listed):
            p = near[i, q] if by == 0.0 else q
            o = touchable[p]
            for step in range(2 if by > 0.0 else 1):  # apart by REACH: not near; apart: clear now
                test_by = by if step == 0 else 0.0
                s0, s1, s2 = axpos[a, 0] - oxpos[o, 0], axpos[a, 1] - oxpos[o, 1], axpos[a, 2] - oxpos[o, 2]
                if kind[p] == 0:  # the half-space under the plane (its normal: the frame's z)
                    separated = s0 * oxmat[o, 2] + s1 * oxmat[o, 5] + s2 * oxmat[o, 8] > r + test_by
                elif kind[p] != 1:
                    separated = False  # not bounded
                elif s0 * s0 + s1 * s1 + s2 * s2 > (r + test_by + radius[p]) ** 2:
                    separated = True  # the bounding spheres
                else:
                    outside = 0.0  # the centre against o's box, in o's frame
                    for k in range(3):
                        local = s0 * oxmat[o, k] + s1 * oxmat[o, 3 + k] + s2 * oxmat[o, 6 + k] - box[p, k]
                        excess = abs(local) - box[p, 3 + k]
                        if excess > 0.0:
                            outside += excess * excess
                    separated = outside > (r + test_by) ** 2
                if separated:
                    break
                if test_by > 0.0:
                    near[i, count[i]] = p
                    count[i] += 1
                elif kind[p] != 1 or not boxes_apart(axpos, axmat, a, arm_box, i, oxpos, oxmat, o, box, p, m,
                                                     scratch):  # fmt: skip
                    if by > 0.0:
                        count[i] = -1  # the near pairs not all found: found again at the next test
                    return False
    return True


@numba.njit(cache=True, nogil=True)
def clear(axpos, axmat, oxpos, oxmat, arm, arm_box, arm_radius, touchable, kind, box, radius, margin):
    """The bound test at one posture: :func:`clear_near` with every pair found near afresh."""
    reference = np.empty((len(arm), 3))
    near, count = np.empty((len(arm), len(touchable)), dtype=np.int64), np.full(len(arm), -1)
    return clear_near(axpos, axmat, oxpos, oxmat, reference, near, count, np.empty(12), arm, arm_box,
                      arm_radius, touchable, kind, box, radius, margin)  # fmt: skip


@numba.njit(cache=True, nogil=True)
def sweep(kinematics, collision, model, data, chain, chain_data, qpos, model_qpos, first, rows, test, start,
          part, parts, site, ncon, hands, found, passes, sources, targets, axpos, axmat, oxpos, oxmat, arm,
          arm_box, arm_radius, touchable, kind, box, radius, margin):  # fmt: skip
    kinematics(model, data)  # the objects where they are now
    qpos[:] = model_qpos
    n = rows.shape[2]
    reference = np.empty((len(arm), 3))
    near = np.empty((len(arm), len(touchable)), dtype=np.int64)
    count = np.empty(len(arm), dtype=np.int64)
    scratch = np.empty(12)
    for i in range(part, rows.shape[1], parts):
        found[i] = -1
        passes[i] = 0
        count[:] = -1
        for j in range(start[i], rows.shape[0]):
            for k in range(n):
                qpos[first + k] = rows[j, i, k]
            kinematics(chain, chain_data)
            if test[j] and not clear_near(axpos, axmat, oxpos, oxmat, reference, near, count, scratch, arm,
                                          arm_box, arm_radius, touchable, kind, box, radius,
                                          margin):  # fmt: skip
                model_qpos[:] = qpos
                for f in range(len(sources)):  # the arm's frames, as the kinematics of the model sets them
                    targets[f][: sources[f].shape[0]] = sources[f]
                collision(model, data)
                passes[i] += 1
                if ncon[0] > 0:
                    found[i] = j
                    break
            for k in range(3):
                hands[j, i, k] = site[k]
