"""Compiled (numba) kernel of :func:`muscles.path.compute_paths` and :func:`muscles.path.compute_lengths`.

Everything after the Pinocchio kinematics (``muscles.path._bodies``: body placements and the WORLD
joint Jacobians ``data.J`` extended by the driven frames' columns) runs in one ``@njit`` function,
loop by loop over points, cylinders, wrapped segments, straight segments, attachments and elements,
writing into the preallocated arrays of :class:`muscles.model.MuscleData`. The formulas and their
order are those of the numpy kernel (``muscles.path`` and ``muscles.wrapping.wrap_core``, see the
docstrings there), so both give the same results to round-off.

``AVAILABLE`` (:mod:`muscles._jit`) is False when numba cannot be imported or ``MUSCLES_NUMBA=0``;
:mod:`muscles.path` then uses the numpy kernel, as it does while ``muscles._jit.ENABLED`` is False.

The functions are compiled on first use and cached on disk (``cache=True``: in ``__pycache__`` next
to this file when writable, else numba's user-wide cache directory, or ``NUMBA_CACHE_DIR``). If no
cache location is writable the functions are compiled without caching (silently).
"""

from __future__ import annotations

import math

import numpy as np

from muscles import _jit as _jit_switch

__all__ = ["AVAILABLE", "paths_kernel"]

_TWO_PI = 2.0 * np.pi
_ANGLE_SLACK = 1e-12  # as muscles.wrapping
_TINY = 1e-300

_numba = _jit_switch.numba
AVAILABLE = _jit_switch.AVAILABLE


def _jit(fn):
    """``numba.njit(cache=True)``, falling back to no on-disk cache when no cache dir is writable."""
    try:
        return _numba.njit(cache=True, nogil=True)(fn)
    except Exception:  # RuntimeError: no locator available (read-only package dir and user cache)
        return _numba.njit(cache=False, nogil=True)(fn)


def _wrap_one(px, py, pz, qx, qy, qz, rho, rho_sq, s, out):
    """One wrapped segment in cylinder coordinates (see muscles.wrapping; same operation order).

    ``out`` (13,): T1 (3), T2 (3), u1 (3), u2 (3), length. Returns (wrapped, inside, theta).
    """
    # end P
    d0 = math.hypot(px, py)
    ins0 = d0 < rho
    alpha0 = math.atan2(py, px)
    r00 = rho / max(d0, _TINY)
    beta0 = math.acos(min(r00, 1.0))
    ell0 = math.sqrt(max(d0 * d0 - rho_sq, 0.0))
    # end Q
    d1 = math.hypot(qx, qy)
    ins1 = d1 < rho
    alpha1 = math.atan2(qy, qx)
    r01 = rho / max(d1, _TINY)
    beta1 = math.acos(min(r01, 1.0))
    ell1 = math.sqrt(max(d1 * d1 - rho_sq, 0.0))
    inside = ins0 or ins1
    sig = s * (alpha1 - alpha0)
    sig += _ANGLE_SLACK
    sig = sig % _TWO_PI  # Python (and np.mod) semantics: result in [0, 2 pi)
    sig -= _ANGLE_SLACK
    sig = sig - beta0
    sig = sig - beta1
    wrapped = sig > 0.0
    theta = sig if wrapped else 0.0
    if wrapped:
        a0 = s * beta0 + alpha0
        a1 = -s * beta1 + alpha1
        ca0, sa0 = math.cos(a0), math.sin(a0)
        ca1, sa1 = math.cos(a1), math.sin(a1)
        lprt = ell0 + rho * theta
        l2 = lprt + ell1
        dz = qz - pz
        wl = math.sqrt(l2 * l2 + dz * dz)
        tmp = max(l2, _TINY)
        g = 1.0 / max(wl, _TINY)
        uz = dz * g
        g = g * l2
        g *= s
        r0a = max(r00, 1.0)
        r0b = max(r01, 1.0)
        if ins0:
            out[0], out[1], out[2] = px, py, pz
        else:
            out[0] = rho * ca0
            out[1] = rho * sa0
            out[2] = ell0 / tmp * dz + pz
        if ins1:
            out[3], out[4], out[5] = qx, qy, qz
        else:
            out[3] = rho * ca1
            out[4] = rho * sa1
            out[5] = lprt / tmp * dz + pz
        out[6] = -(sa0 * g) * r0a
        out[7] = ca0 * g * r0a
        out[8] = uz
        out[9] = -(sa1 * g) * r0b
        out[10] = ca1 * g * r0b
        out[11] = uz
        out[12] = wl
    else:
        cx, cy, cz = qx - px, qy - py, qz - pz
        sl = math.sqrt(cx * cx + cy * cy + cz * cz)
        t = max(sl, _TINY)
        ux, uy, uz = cx / t, cy / t, cz / t
        mx, my, mz = (px + qx) * 0.5, (py + qy) * 0.5, (pz + qz) * 0.5
        out[0], out[1], out[2] = mx, my, mz
        out[3], out[4], out[5] = mx, my, mz
        out[6], out[7], out[8] = ux, uy, uz
        out[9], out[10], out[11] = ux, uy, uz
        out[12] = sl
    return wrapped, inside, theta


def _sphere_frame(xa, ap, aq, cx, cy, cz, out):
    """``out[0]`` = [B^T | c] (segment basis -> world), ``out[1]`` = [B | -B c] for the sphere wrap of P = xa[ap],
    Q = xa[aq] about the centre c: the rows of B as in muscles.wrapping.sphere_basis (same operations)."""
    px, py, pz = xa[ap, 0] - cx, xa[ap, 1] - cy, xa[ap, 2] - cz
    qx, qy, qz = xa[aq, 0] - cx, xa[aq, 1] - cy, xa[aq, 2] - cz
    dp = math.sqrt(px * px + py * py + pz * pz)
    if dp > _TINY:
        e1x, e1y, e1z = px / dp, py / dp, pz / dp
    else:
        e1x, e1y, e1z = 1.0, 0.0, 0.0
    nx, ny, nz = py * qz - pz * qy, pz * qx - px * qz, px * qy - py * qx
    nn = math.sqrt(nx * nx + ny * ny + nz * nz)
    dq = math.sqrt(qx * qx + qy * qy + qz * qz)
    if nn <= 1e-12 * max(dp * dq, _TINY):  # collinear: a fixed normal of P
        hx, hy, hz = (1.0, 0.0, 0.0) if abs(e1x) < 0.9 else (0.0, 1.0, 0.0)
        nx, ny, nz = e1y * hz - e1z * hy, e1z * hx - e1x * hz, e1x * hy - e1y * hx
        nn = math.sqrt(nx * nx + ny * ny + nz * nz)
    e3x, e3y, e3z = nx / nn, ny / nn, nz / nn
    e2x, e2y, e2z = e3y * e1z - e3z * e1y, e3z * e1x - e3x * e1z, e3x * e1y - e3y * e1x
    rows = ((e1x, e1y, e1z), (e2x, e2y, e2z), (e3x, e3y, e3z))
    for i in range(3):
        for j in range(3):
            out[1, i, j] = rows[i][j]
            out[0, j, i] = rows[i][j]
    out[0, 0, 3], out[0, 1, 3], out[0, 2, 3] = cx, cy, cz
    for i in range(3):
        out[1, i, 3] = -(rows[i][0] * cx + rows[i][1] * cy + rows[i][2] * cz)


def _paths(jac, placements, jworld, v, has_v,
           point_body, point_attachment, point_local,
           cyl_body, cyl_g, wrap_cyl, wrap_start, wrap_position, wrap_radius, wrap_radius_sq, wrap_side,
           wrap_is_sphere, segment_start, segment_position, element_segment_start,
           direction_table_rows, attachment_body, slot_row, slot_mask, n_slots, driven_v,
           cyl_work, wrap_out,
           attachment_positions, point_positions, tangent_points, wrapped, inside, wrap_angles,
           segment_lengths, lengths, rowdir, directions, direction_in, direction_out, unit_wrenches,
           moment_arms, velocities):
    """Kernel behind compute_paths (``jac`` True) and compute_lengths (``jac`` False).

    ``placements`` (nb, 3, 4) and ``jworld`` (6, nv + nd) as filled by ``muscles.path._bodies``;
    index arrays from MuscleModel (see ``MuscleModel._compile_fast_plan``); ``cyl_work``
    (n_cyl, 2, 3, 4) and ``wrap_out`` (13,) scratch; the rest are the MuscleData fields.
    """
    xa = attachment_positions
    # 1. path points: x = R_b c + o_b
    for p in range(point_body.shape[0]):
        b = point_body[p]
        a = point_attachment[p]
        for i in range(3):
            x = (placements[b, i, 0] * point_local[p, 0] + placements[b, i, 1] * point_local[p, 1]
                 + placements[b, i, 2] * point_local[p, 2] + placements[b, i, 3])
            xa[a, i] = x
            point_positions[p, i] = x
    # 2. cylinders: [A | t] = H_body G (cylinder -> world) and its inverse [A^T | -A^T t]
    for c in range(cyl_body.shape[0]):
        b = cyl_body[c]
        for i in range(3):
            for j in range(4):
                cyl_work[c, 0, i, j] = (placements[b, i, 0] * cyl_g[c, 0, j] + placements[b, i, 1] * cyl_g[c, 1, j]
                                        + placements[b, i, 2] * cyl_g[c, 2, j] + placements[b, i, 3] * cyl_g[c, 3, j])
        for i in range(3):
            for j in range(3):
                cyl_work[c, 1, i, j] = cyl_work[c, 0, j, i]
        for i in range(3):
            cyl_work[c, 1, i, 3] = -(cyl_work[c, 0, 0, i] * cyl_work[c, 0, 0, 3] + cyl_work[c, 0, 1, i] * cyl_work[c, 0, 1, 3]
                                     + cyl_work[c, 0, 2, i] * cyl_work[c, 0, 2, 3])
    # 3. wrapped segments (P = wrap_start, T1, T2, Q consecutive attachments)
    o = wrap_out
    sphere_work = np.empty((2, 3, 4))
    for w in range(wrap_start.shape[0]):
        c = wrap_cyl[w]
        ap = wrap_start[w]
        aq = ap + 3
        f = cyl_work[c, 1]
        m = cyl_work[c, 0]
        if wrap_is_sphere[w]:  # this segment's basis (muscles.wrapping.sphere_basis) about the centre
            _sphere_frame(xa, ap, aq, m[0, 3], m[1, 3], m[2, 3], sphere_work)
            f = sphere_work[1]
            m = sphere_work[0]
        px = f[0, 0] * xa[ap, 0] + f[0, 1] * xa[ap, 1] + f[0, 2] * xa[ap, 2] + f[0, 3]
        py = f[1, 0] * xa[ap, 0] + f[1, 1] * xa[ap, 1] + f[1, 2] * xa[ap, 2] + f[1, 3]
        pz = f[2, 0] * xa[ap, 0] + f[2, 1] * xa[ap, 1] + f[2, 2] * xa[ap, 2] + f[2, 3]
        qx = f[0, 0] * xa[aq, 0] + f[0, 1] * xa[aq, 1] + f[0, 2] * xa[aq, 2] + f[0, 3]
        qy = f[1, 0] * xa[aq, 0] + f[1, 1] * xa[aq, 1] + f[1, 2] * xa[aq, 2] + f[1, 3]
        qz = f[2, 0] * xa[aq, 0] + f[2, 1] * xa[aq, 1] + f[2, 2] * xa[aq, 2] + f[2, 3]
        wr, ins, theta = _wrap_one(px, py, pz, qx, qy, qz, wrap_radius[w], wrap_radius_sq[w], wrap_side[w], o)
        wrapped[w] = wr
        inside[w] = ins
        wrap_angles[w] = theta
        for k in range(2):  # tangent points to the world
            for i in range(3):
                x = m[i, 0] * o[3 * k] + m[i, 1] * o[3 * k + 1] + m[i, 2] * o[3 * k + 2] + m[i, 3]
                tangent_points[w, k, i] = x
                xa[ap + 1 + k, i] = x
        segment_lengths[wrap_position[w]] = o[12]
        if jac:  # u1 at row P (P -> T1), u2 at row T2 (T2 -> Q)
            for i in range(3):
                rowdir[ap, i] = m[i, 0] * o[6] + m[i, 1] * o[7] + m[i, 2] * o[8]
                rowdir[ap + 2, i] = m[i, 0] * o[9] + m[i, 1] * o[10] + m[i, 2] * o[11]
    # 4. straight segments a -> a + 1
    for s in range(segment_start.shape[0]):
        a = segment_start[s]
        dx = xa[a + 1, 0] - xa[a, 0]
        dy = xa[a + 1, 1] - xa[a, 1]
        dz = xa[a + 1, 2] - xa[a, 2]
        ln = math.sqrt(dx * dx + dy * dy + dz * dz)
        segment_lengths[segment_position[s]] = ln
        if jac:
            t = max(ln, _TINY)
            rowdir[a, 0] = dx / t
            rowdir[a, 1] = dy / t
            rowdir[a, 2] = dz / t
    ne = lengths.shape[0]
    nseg = segment_lengths.shape[0]
    for e in range(ne):
        stop = element_segment_start[e + 1] if e + 1 < ne else nseg
        acc = 0.0
        for k in range(element_segment_start[e], stop):
            acc += segment_lengths[k]
        lengths[e] = acc
    if not jac:
        return
    # 5. direction table, directions in / out, unit wrenches about the body origins
    for k in range(direction_table_rows.shape[0]):
        r = direction_table_rows[k]
        for i in range(3):
            directions[k, i] = rowdir[r, i]
    na = xa.shape[0]
    for a in range(na):
        b = attachment_body[a]
        for i in range(3):
            direction_out[a, i] = rowdir[a, i]
            direction_in[a, i] = rowdir[a - 1, i] if a > 0 else 0.0
        fx = direction_out[a, 0] - direction_in[a, 0]
        fy = direction_out[a, 1] - direction_in[a, 1]
        fz = direction_out[a, 2] - direction_in[a, 2]
        rx = xa[a, 0] - placements[b, 0, 3]
        ry = xa[a, 1] - placements[b, 1, 3]
        rz = xa[a, 2] - placements[b, 2, 3]
        unit_wrenches[a, 0] = fx
        unit_wrenches[a, 1] = fy
        unit_wrenches[a, 2] = fz
        unit_wrenches[a, 3] = ry * fz - rz * fy
        unit_wrenches[a, 4] = rz * fx - rx * fz
        unit_wrenches[a, 5] = rx * fy - ry * fx
    # 6. moment arms from the body-crossing segments: R[e, j] = sum_s mask (u, x x u) . J_world[:, j]
    nv = moment_arms.shape[1]
    nc = jworld.shape[1]
    line = np.empty(6)
    for e in range(ne):
        for j in range(nv):
            moment_arms[e, j] = 0.0
        for k in range(n_slots):
            sl = e * n_slots + k
            r = slot_row[sl]
            ux, uy, uz = rowdir[r, 0], rowdir[r, 1], rowdir[r, 2]
            x0, x1, x2 = xa[r, 0], xa[r, 1], xa[r, 2]
            line[0], line[1], line[2] = ux, uy, uz
            line[3] = x1 * uz - x2 * uy
            line[4] = x2 * ux - x0 * uz
            line[5] = x0 * uy - x1 * ux
            for j in range(nc):
                mk = slot_mask[sl, j]
                if mk != 0.0:
                    pj = (line[0] * jworld[0, j] + line[1] * jworld[1, j] + line[2] * jworld[2, j]
                          + line[3] * jworld[3, j] + line[4] * jworld[4, j] + line[5] * jworld[5, j]) * mk
                    col = j if j < nv else driven_v[j - nv]
                    moment_arms[e, col] += pj
    # 7. velocities dL/dt = -R v
    for e in range(ne):
        acc = 0.0
        if has_v:
            for j in range(nv):
                acc += moment_arms[e, j] * v[j]
        velocities[e] = -acc


if AVAILABLE:
    _wrap_one = _jit(_wrap_one)
    _sphere_frame = _jit(_sphere_frame)
    paths_kernel = _jit(_paths)
else:
    paths_kernel = None
