"""The compiled muscle model (:class:`MuscleModel`) and its work arrays (:class:`MuscleData`).

The split follows Pinocchio: a :class:`MuscleModel` is immutable — element definitions, wrapping
surfaces (cylinders and spheres), driven frames, per-element parameters, and the index arrays compiled against one
``pinocchio.Model``; a :class:`MuscleData` holds the arrays that :func:`muscles.path.compute_paths`
fills for one configuration.

Definitions (:mod:`muscles.definitions`)
----------------------------------------
* :class:`PathPoint` — a point fixed in a frame (a Pinocchio frame or a driven frame), m.
* :class:`Cylinder` — a wrapping cylinder fixed in a frame: centre, unit axis (in that frame), radius.
* :class:`Sphere` — a wrapping sphere fixed in a frame: centre, radius.
* :class:`Wrap` — on an element: surface name, the segment index ``k`` (it acts between path points
  k and k+1), and the side (over a cylinder +1: the path travels counter-clockwise about the cylinder
  axis from point k to point k+1; -1: clockwise; 0: not yet chosen — resolve with
  :func:`muscles.path.resolve_wrapping_sides` before computing paths; over a sphere always +1).
* :class:`MuscleElement` — name, ordered points (origin, via points, insertion), optional wrap,
  float ``parameters`` (e.g. ``optimal_fibre_length`` m, ``tendon_slack_length`` m, ``pennation``
  rad, ``pcsa`` m^2, ``mass`` kg) and string ``tags`` (e.g. ``part``, ``group``, ``side``).
* :class:`muscles.coupling.DrivenFrame` — a frame moving relative to a Pinocchio frame as a smooth
  function of one coordinate.

``MuscleModel.parameters[key]`` is a read-only float array over the elements (NaN where an element
does not give that key), ``MuscleModel.tags[key]`` a tuple of strings ("" where missing), so the Hill
model and the load sharing can work vectorised.

File format
-----------
:func:`save_muscle_model` / :func:`load_muscle_model` write and read JSON; the format is documented in
``docs/muscle_file_format.md``. In short::

    {
      "format": "muscles.paths", "version": 2,
      "units": "SI: m, rad; parameters as given",
      "driven_frames": [{"name", "parent_frame", "coordinate", "axis", "point", "rotation",
                         "translation", "coordinate_samples", "angle_samples"}],
      "surfaces": [{"shape": "cylinder", "name", "frame", "centre", "axis", "radius"}
                   | {"shape": "sphere", "name", "frame", "centre", "radius"}],
      "elements": [{"name", "points": [{"frame", "position"}, ...],
                    "wrap": {"surface", "segment", "side"} | null,
                    "parameters": {key: float}, "tags": {key: str}}]
    }

Bodies and attachments
----------------------
Internally each point is re-expressed in a *body*: the Pinocchio joint carrying its frame (points of
all frames on one joint share one Jacobian), or a driven frame. ``body_names``, ``body_joint``
(Pinocchio joint id, for a driven frame the joint of its parent frame) and ``body_is_driven`` describe
them. *Attachments* are the path points and the two tangent points of every wrapped segment, ordered
element by element (within an element: its points in order with T1, T2 inserted between points k and
k+1). ``attachment_element``, ``attachment_body`` and ``attachment_kind`` (0 path point, 1 T1, 2 T2)
describe them; ``point_attachment`` maps the path points (numbered element by element) to
attachments.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import MappingProxyType
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from .coupling import DrivenFrame, compile_driven_frame
from .definitions import Cylinder, MuscleElement, PathPoint, Sphere, Wrap, readonly, surface_from_dict
from .wrapping import _CoreWork, cylinder_basis

__all__ = [
    "PathPoint",
    "Cylinder",
    "Sphere",
    "Wrap",
    "MuscleElement",
    "MuscleModel",
    "MuscleData",
    "save_muscle_model",
    "load_muscle_model",
    "FORMAT_NAME",
    "FORMAT_VERSION",
]

FORMAT_NAME = "muscles.paths"
FORMAT_VERSION = 2  # 2: "surfaces" (cylinders and spheres) and wrap "surface"; version 1 ("cylinders") is read too

ATTACHMENT_POINT, ATTACHMENT_TANGENT_1, ATTACHMENT_TANGENT_2 = 0, 1, 2


class MuscleModel:
    """Immutable muscle path model compiled against one Pinocchio model.

    Parameters
    ----------
    model : pinocchio.Model
        The skeleton. Only its frames and joints are used (and must not change afterwards).
    elements : sequence of MuscleElement
    surfaces : sequence of Cylinder or Sphere, optional
        The wrapping surfaces the elements' wraps name.
    driven_frames : sequence of muscles.coupling.DrivenFrame, optional

    Attributes
    ----------
    names : tuple of str
        Element names, in order (rows of the moment-arm matrix).
    n_elements, nv, nq : int
    parameters : mapping of str to ndarray (n_elements,)
        Read-only float arrays (NaN where missing).
    tags : mapping of str to tuple of str
    elements, surfaces, driven_frames : tuple
        The definitions.
    """

    def __init__(self, model, elements: Sequence[MuscleElement], surfaces: Sequence[Cylinder | Sphere] = (),
                 driven_frames: Sequence[DrivenFrame] = ()):
        self.surfaces = tuple(surfaces)
        spheres = {c.name for c in self.surfaces if isinstance(c, Sphere)}
        # a wrap over a sphere has no side to choose: stored as +1 whatever it was given (definitions.Wrap)
        self.elements = tuple(MuscleElement(e.name, e.points, Wrap(e.wrap.surface, e.wrap.segment, 1), e.parameters, e.tags)
                              if e.wrap is not None and e.wrap.surface in spheres and e.wrap.side != 1 else e
                              for e in elements)
        self.driven_frames = tuple(driven_frames)
        self.nq = int(model.nq)
        self.nv = int(model.nv)
        self.model_name = str(model.name)
        self.names = tuple(e.name for e in self.elements)
        self.n_elements = len(self.elements)
        if self.n_elements == 0:
            raise ValueError("a MuscleModel needs at least one element")
        if len(set(self.names)) != len(self.names):
            dup = sorted({n for n in self.names if self.names.count(n) > 1})
            raise ValueError(f"duplicate element names: {dup}")
        self._index = {n: i for i, n in enumerate(self.names)}
        self._compile(model)
        self._collect_parameters()

    # ------------------------------------------------------------------ compile
    def _compile(self, model):
        drivens = {}
        for d in self.driven_frames:
            if d.name in drivens:
                raise ValueError(f"duplicate driven frame {d.name!r}")
            drivens[d.name] = compile_driven_frame(model, d)
        surfaces = {}
        for c in self.surfaces:
            if not isinstance(c, (Cylinder, Sphere)):
                raise TypeError(f"wrapping surface {c!r}: expected a Cylinder or a Sphere")
            if c.name in surfaces:
                raise ValueError(f"duplicate wrapping surface {c.name!r}")
            surfaces[c.name] = c

        # bodies: Pinocchio joints referenced (directly or as parents of driven frames), then driven frames
        def frame_of(name, who):
            if name in drivens:
                return None
            if not model.existFrame(name):
                raise ValueError(f"{who}: no Pinocchio frame or driven frame named {name!r}")
            return model.frames[model.getFrameId(name)]

        joints = set()
        for e in self.elements:
            for p in e.points:
                f = frame_of(p.frame, f"element {e.name!r}")
                if f is not None:
                    joints.add(int(f.parentJoint))
            if e.wrap is not None:
                if e.wrap.surface not in surfaces:
                    raise ValueError(f"element {e.name!r}: no wrapping surface {e.wrap.surface!r}")
        for c in self.surfaces:
            f = frame_of(c.frame, f"wrapping surface {c.name!r}")
            if f is not None:
                joints.add(int(f.parentJoint))
        for cdf in drivens.values():
            joints.add(cdf.parent_joint)
        joint_ids = sorted(joints)
        driven_names = [d.name for d in self.driven_frames]
        body_of_joint = {j: k for k, j in enumerate(joint_ids)}
        body_of_driven = {n: len(joint_ids) + k for k, n in enumerate(driven_names)}
        self.body_names = tuple([model.names[j] for j in joint_ids] + driven_names)
        self.body_joint = readonly(np.array(joint_ids + [drivens[n].parent_joint for n in driven_names], dtype=np.intp))
        self.body_is_driven = readonly(np.array([False] * len(joint_ids) + [True] * len(driven_names)))
        self.n_bodies = len(self.body_names)
        self._joint_ids = tuple(joint_ids)
        self._compiled_driven = tuple(drivens[n] for n in driven_names)
        self._driven_parent_body = tuple(body_of_joint[drivens[n].parent_joint] for n in driven_names)

        def body_and_transform(frame_name, who):
            """Body index and (R, p) taking frame coordinates to body coordinates."""
            if frame_name in drivens:
                return body_of_driven[frame_name], np.eye(3), np.zeros(3)
            f = frame_of(frame_name, who)
            return body_of_joint[int(f.parentJoint)], np.array(f.placement.rotation), np.array(f.placement.translation)

        att_body, att_element, att_kind = [], [], []
        point_att, point_local, point_body = [], [], []
        seg_a, seg_b, seg_pos = [], [], []
        wrap_p, wrap_q, wrap_pos, wrap_element, t1_att, t2_att = [], [], [], [], [], []
        wrap_body, wrap_centre, wrap_basis, wrap_radius, wrap_side, wrap_cyl = [], [], [], [], [], []
        wrap_sphere = []
        el_seg_start, el_att_start = [], []
        n_seg = 0
        cyl_cache = {}
        for ie, e in enumerate(self.elements):
            el_seg_start.append(n_seg)
            el_att_start.append(len(att_body))
            pts_att = []
            k_wrap = e.wrap.segment if e.wrap is not None else -1
            for ip, p in enumerate(e.points):
                b, rot, trans = body_and_transform(p.frame, f"element {e.name!r}")
                a = len(att_body)
                att_body.append(b)
                att_element.append(ie)
                att_kind.append(ATTACHMENT_POINT)
                point_att.append(a)
                point_local.append(rot @ p.position + trans)
                point_body.append(b)
                pts_att.append(a)
                if ip == k_wrap:
                    c = surfaces[e.wrap.surface]
                    sphere = isinstance(c, Sphere)
                    if c.name not in cyl_cache:
                        cb, crot, ctrans = body_and_transform(c.frame, f"wrapping surface {c.name!r}")
                        # a sphere's basis is per segment and configuration (wrapping.sphere_basis): the frame's axes here
                        basis = np.eye(3) if sphere else cylinder_basis(c.axis)
                        cyl_cache[c.name] = (cb, crot @ c.centre + ctrans, basis @ crot.T)
                    cb, centre_b, basis_b = cyl_cache[c.name]
                    for kind in (ATTACHMENT_TANGENT_1, ATTACHMENT_TANGENT_2):
                        (t1_att if kind == ATTACHMENT_TANGENT_1 else t2_att).append(len(att_body))
                        att_body.append(cb)
                        att_element.append(ie)
                        att_kind.append(kind)
                    wrap_body.append(cb)
                    wrap_centre.append(centre_b)
                    wrap_basis.append(basis_b)
                    wrap_radius.append(c.radius)
                    wrap_side.append(e.wrap.side)
                    wrap_sphere.append(sphere)
                    wrap_element.append(ie)
                    wrap_cyl.append(c.name)
            for k in range(len(pts_att) - 1):
                if k == k_wrap:
                    wrap_p.append(pts_att[k])
                    wrap_q.append(pts_att[k + 1])
                    wrap_pos.append(n_seg)
                else:
                    seg_a.append(pts_att[k])
                    seg_b.append(pts_att[k + 1])
                    seg_pos.append(n_seg)
                n_seg += 1
        n_att = len(att_body)
        n_sn = len(seg_a)
        n_w = len(wrap_p)
        ip = np.intp
        self.n_attachments = n_att
        self.n_points = len(point_att)
        self.n_segments = n_seg
        self.n_straight_segments = n_sn
        self.n_wrapped = n_w
        self.attachment_body = readonly(np.array(att_body, dtype=ip))
        self.attachment_element = readonly(np.array(att_element, dtype=ip))
        self.attachment_kind = readonly(np.array(att_kind, dtype=np.int8))
        self.point_attachment = readonly(np.array(point_att, dtype=ip))
        self.point_body = readonly(np.array(point_body, dtype=ip))
        self.point_local = readonly(np.array(point_local, dtype=float).reshape(-1, 3))
        self.element_point_start = readonly(np.cumsum([0] + [len(e.points) for e in self.elements]).astype(ip))
        self.element_attachment_start = readonly(np.array(el_att_start + [n_att], dtype=ip))
        self.element_segment_start = readonly(np.array(el_seg_start, dtype=ip))
        self.segment_start = readonly(np.array(seg_a, dtype=ip))
        self.segment_end = readonly(np.array(seg_b, dtype=ip))
        self.segment_position = readonly(np.array(seg_pos, dtype=ip))
        self.wrap_start = readonly(np.array(wrap_p, dtype=ip))
        self.wrap_end = readonly(np.array(wrap_q, dtype=ip))
        self.wrap_position = readonly(np.array(wrap_pos, dtype=ip))
        self.wrap_element = readonly(np.array(wrap_element, dtype=ip))
        self.wrap_surface = tuple(wrap_cyl)
        self.wrap_tangent_1 = readonly(np.array(t1_att, dtype=ip))
        self.wrap_tangent_2 = readonly(np.array(t2_att, dtype=ip))
        self.wrap_body = readonly(np.array(wrap_body, dtype=ip))
        self.wrap_centre = readonly(np.array(wrap_centre, dtype=float).reshape(-1, 3))
        self.wrap_basis = readonly(np.array(wrap_basis, dtype=float).reshape(-1, 3, 3))
        self.wrap_radius = readonly(np.array(wrap_radius, dtype=float))
        self.wrap_side = readonly(np.array(wrap_side, dtype=float))
        self.wrap_is_sphere = readonly(np.array(wrap_sphere, dtype=bool))

        # direction table rows: [straight segments | u1 of wraps | u2 of wraps | zero]
        zero_row = n_sn + 2 * n_w
        att_in = np.full(n_att, zero_row, dtype=ip)
        att_out = np.full(n_att, zero_row, dtype=ip)
        att_out[np.array(seg_a, dtype=ip)] = np.arange(n_sn)
        att_in[np.array(seg_b, dtype=ip)] = np.arange(n_sn)
        wr = np.arange(n_w)
        att_out[np.array(wrap_p, dtype=ip)] = n_sn + wr      # P -> T1
        att_in[np.array(t1_att, dtype=ip)] = n_sn + wr       # arrives at T1 along u1
        att_out[np.array(t2_att, dtype=ip)] = n_sn + n_w + wr  # leaves T2 along u2
        att_in[np.array(wrap_q, dtype=ip)] = n_sn + n_w + wr   # arrives at Q along u2
        self.attachment_in = readonly(att_in)
        self.attachment_out = readonly(att_out)
        self.n_direction_rows = zero_row + 1

        # (element, body) pairs for the batched moment arms: attachments sorted by (element, body)
        ae = np.array(att_element, dtype=ip)
        ab = np.array(att_body, dtype=ip)
        perm = np.lexsort((ab, ae))
        key = ae[perm] * (self.n_bodies + 1) + ab[perm]
        starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
        self._pair_permutation = readonly(perm.astype(ip))
        self._pair_start = readonly(starts.astype(ip))
        pair_element = ae[perm][starts]
        pair_body = ab[perm][starts]
        per_body = []
        for b in range(self.n_bodies):
            jid = int(self.body_joint[b])
            cols = [] if jid == 0 else [c for s in model.supports[jid] if s > 0
                                        for c in range(model.idx_vs[s], model.idx_vs[s] + model.nvs[s])]
            if self.body_is_driven[b]:
                cols = sorted(set(cols) | {self._compiled_driven[b - len(joint_ids)].idx_v})
            pairs = np.flatnonzero(pair_body == b)
            if len(cols) and pairs.size:
                per_body.append((b, readonly(pairs), readonly(pair_element[pairs][:, None]),
                                 readonly(np.array(cols, dtype=ip))))
        self._pair_bodies = tuple(per_body)

        self._compile_fast_plan(model)

        # CSR pattern of the (elements x 6 n_bodies) matrix of unit wrenches: R = W @ J_bodies
        counts = np.bincount(np.array(att_element, dtype=ip), minlength=self.n_elements)
        self._csr_indptr = readonly(np.concatenate([[0], np.cumsum(6 * counts)]).astype(np.int32))
        self._csr_indices = readonly((6 * np.array(att_body, dtype=np.int32)[:, None]
                                       + np.arange(6, dtype=np.int32)[None, :]).ravel())

    def _compile_fast_plan(self, model):
        """Index arrays and constants of the vectorised kernel of :func:`muscles.path.compute_paths`.

        * Attachments ``a`` and ``a + 1`` of one element are consecutive path points (a straight
          segment) or P -> T1, T1 -> T2, T2 -> Q of a wrap: every segment is a *row* ``a`` of the
          differences of consecutive attachment positions.
        * Body Jacobians come from ``data.J`` (all joint columns, WORLD frame) masked by each body's
          support; a driven frame adds one extra column (its own angle's motion) at the end.
        * Moment arms: only segments whose two ends lie on different bodies contribute (a segment
          within one body has a constant length). A line segment with unit direction u through x
          carries the world wrench (u, x x u) (Pluecker coordinates, equal at both ends), so
          ``R[e, j] = sum_s (m_start(s)[j] - m_end(s)[j]) (u_s, x_s x u_s) . J_world[:, j]`` with
          m_b the 0/1 support mask of body b over the (extended) columns. The crossing segments are
          laid out in ``K`` slots per element (padded with a zero row).
        """
        na, nv, nb, nw = self.n_attachments, self.nv, self.n_bodies, self.n_wrapped
        ip = np.intp
        nj = len(self._joint_ids)
        nd = len(self._compiled_driven)
        if not (np.array_equal(self.segment_end, self.segment_start + 1)
                and np.array_equal(self.wrap_tangent_1, self.wrap_start + 1)
                and np.array_equal(self.wrap_tangent_2, self.wrap_start + 2)
                and np.array_equal(self.wrap_end, self.wrap_start + 3)):
            raise AssertionError("internal: attachments of a segment are not consecutive")
        self._sides_resolved = bool(nw == 0 or np.all(self.wrap_side != 0))
        # path points as homogeneous columns (tangent attachments: zero columns)
        local_h = np.zeros((4, na))
        local_h[:3, self.point_attachment] = self.point_local.T
        local_h[3, self.point_attachment] = 1.0
        self._attachment_local_h = readonly(local_h)
        att_point_body = np.zeros(na, dtype=ip)
        att_point_body[self.point_attachment] = self.point_body
        # flat index into (3 n_bodies, na): row 3 b + i, column a
        self._attachment_take = readonly(((3 * att_point_body[:, None] + np.arange(3)[None, :]) * na
                                           + np.arange(na)[:, None]).astype(ip))
        # rows: 1 for straight segments (row a = segment a -> a+1)
        row_straight = np.zeros(max(na - 1, 0))
        row_straight[self.segment_start] = 1.0
        self._row_straight = readonly(row_straight[:, None])
        # wrapped rows: u1 at row P (P -> T1), u2 at row T2 (T2 -> Q)
        self._wrap_pq = readonly(np.stack([self.wrap_start, self.wrap_end]).astype(ip))
        self._wrap_u_rows_flat = readonly((3 * np.stack([self.wrap_start, self.wrap_tangent_2])[:, :, None]
                                            + np.arange(3)).astype(ip))
        self._wrap_t_flat = readonly((3 * np.stack([self.wrap_tangent_1, self.wrap_tangent_2], axis=1)[:, :, None]
                                       + np.arange(3)).astype(ip))
        seg_row = np.empty(self.n_segments, dtype=ip)
        seg_row[self.segment_position] = self.segment_start
        seg_row[self.wrap_position] = self.wrap_start
        self._segment_row = readonly(seg_row)
        # cylinders used by the wraps: body and the placement G = [[B^T, c], [0, 1]] in the body
        # (cylinder coordinates -> body coordinates); stacked matrices act on homogeneous columns
        cyl_names = sorted(set(self.wrap_surface))
        cyl_index = {n: i for i, n in enumerate(cyl_names)}
        wc = np.array([cyl_index[n] for n in self.wrap_surface], dtype=ip)
        ncyl = len(cyl_names)
        first = [self.wrap_surface.index(n) for n in cyl_names]
        gcyl = np.zeros((ncyl, 4, 4))
        for i, w0 in enumerate(first):
            gcyl[i, :3, :3] = self.wrap_basis[w0].T
            gcyl[i, :3, 3] = self.wrap_centre[w0]
            gcyl[i, 3, 3] = 1.0
        self._cyl_body = readonly(np.array([self.wrap_body[w0] for w0 in first], dtype=ip))
        self._cyl_g = readonly(gcyl)
        self._n_cyl = ncyl
        self._wrap_cyl = readonly(wc)  # cylinder (index into _cyl_body / _cyl_g) of each wrap
        wr = np.arange(nw)
        pq_att = np.stack([self.wrap_start, self.wrap_end])  # (2, nw)
        self._wrap_x_take = readonly((3 * pq_att.reshape(1, -1) + np.arange(3)[:, None]).astype(ip))  # (3, 2 nw)
        self._wrap_pq_take = readonly(((3 * wc[None, None, :] + np.arange(3)[:, None, None]) * (2 * nw)
                                        + np.arange(2)[None, :, None] * nw + wr[None, None, :]).astype(ip))
        self._wrap_t_take = readonly(((3 * wc[:, None, None] + np.arange(3)[None, None, :]) * (4 * nw)
                                       + np.arange(2)[None, :, None] * nw + wr[:, None, None]).astype(ip))
        self._wrap_u_take = readonly(((3 * wc[None, :, None] + np.arange(3)[None, None, :]) * (4 * nw)
                                       + (2 + np.arange(2))[:, None, None] * nw + wr[None, :, None]).astype(ip))
        self._wrap_radius_sq = readonly(self.wrap_radius * self.wrap_radius)
        self._wrap_side_pq = readonly(np.stack([self.wrap_side, -self.wrap_side]))
        self._wrap_sphere_index = readonly(np.flatnonzero(self.wrap_is_sphere).astype(ip))
        self._wrap_sphere_cyl = readonly(wc[self._wrap_sphere_index])

        # support masks over the extended columns (nv joint columns + one per driven frame)
        nc = nv + nd
        mask = np.zeros((nb, nc))
        for b in range(nb):
            jid = int(self.body_joint[b])
            if jid:
                for s in model.supports[jid]:
                    if s > 0:
                        mask[b, model.idx_vs[s]:model.idx_vs[s] + model.nvs[s]] = 1.0
            if self.body_is_driven[b]:
                mask[b, nv + (b - nj)] = 1.0
        self._body_mask = readonly(mask[:, None, :nv].copy())  # (nb, 1, nv) for the LWA body Jacobians
        self._joint_body_index = readonly(np.array([b for b, j in enumerate(self._joint_ids) if j != 0], dtype=ip))
        self._joint_body_ids = tuple(j for j in self._joint_ids if j != 0)
        self._joint_body_index_list = tuple(int(b) for b in self._joint_body_index)
        self._n_joint_bodies = nj
        self._n_driven = nd
        # the rows behind MuscleData.directions ([straight | u1 | u2 | zero]) in the row-direction table
        self._direction_table_rows = readonly(np.concatenate(
            [self.segment_start, self.wrap_start, self.wrap_tangent_2, [na - 1]]).astype(ip))
        # crossing line segments in slots
        line = np.zeros(max(na - 1, 0), dtype=bool)
        line[self.segment_start] = True
        line[self.wrap_start] = True
        line[self.wrap_tangent_2] = True
        ab = self.attachment_body
        rows = np.flatnonzero(line & (ab[:-1] != ab[1:]))
        el = self.attachment_element[rows]
        counts = np.bincount(el, minlength=self.n_elements)
        k_slots = max(int(counts.max()) if counts.size else 0, 1)
        slot_row = np.full((self.n_elements, k_slots), na - 1, dtype=ip)  # row na - 1: always zero
        slot_mask = np.zeros((self.n_elements, k_slots, nc))
        fill = np.zeros(self.n_elements, dtype=ip)
        for r, e in zip(rows, el):
            slot_row[e, fill[e]] = r
            slot_mask[e, fill[e]] = mask[ab[r]] - mask[ab[r + 1]]
            fill[e] += 1
        self._slot_row = readonly(slot_row.reshape(-1))
        self._slot_mask = readonly(slot_mask)
        self._slot_mask_flat = readonly(slot_mask.reshape(-1, nc))
        self._n_slots = k_slots
        # driven frames: placement in the parent joint's frame and Jacobian column, linear in
        # (1, sin phi, 1 - cos phi) and dphi (1, sin phi, 1 - cos phi):
        #   [A | b] = Rp Rot(phi) [R0 | p0 - c] + [0 | tp + Rp c],  k = a' x (b - c'),  a' = Rp a
        # as a 4 x 6 matrix [[A, b, k, a'], [0, 0, 0, 1, 0, 0]] acting on the joint's homogeneous placement.
        gs = np.zeros((nd, 6, 24))
        for k, cdf in enumerate(self._compiled_driven):
            d = cdf.definition
            rp, tp = np.asarray(cdf.parent_rotation), np.asarray(cdf.parent_translation)
            kk, kk2 = cdf._axis_skew, cdf._axis_skew2
            a_p = rp @ d.axis
            c_p = tp + rp @ d.point
            pc = d.translation - d.point
            for i, rot in enumerate((np.eye(3), kk, kk2)):
                g = np.zeros((4, 6))
                g[:3, :3] = rp @ rot @ d.rotation
                g[:3, 3] = rp @ rot @ pc
                if i == 0:
                    g[:3, 3] += c_p
                    g[3, 3] = 1.0
                gs[k, i] = g.reshape(-1)
                bvec = g[:3, 3] - (c_p if i == 0 else 0.0)
                h = np.zeros((4, 6))
                h[:3, 4] = np.cross(a_p, bvec)
                if i == 0:
                    h[:3, 5] = a_p
                gs[k, 3 + i] = h.reshape(-1)
        self._driven_g = readonly(gs)
        self._driven_parent = readonly(np.array(self._driven_parent_body, dtype=ip))
        self._driven_q = tuple(cdf.idx_q for cdf in self._compiled_driven)
        self._driven_v = readonly(np.array([cdf.idx_v for cdf in self._compiled_driven], dtype=ip))
        self._driven_v_list = tuple(int(cdf.idx_v) for cdf in self._compiled_driven)
        # flat indices of the driven frames' extra column in body_jacobians (nb, 6, nv)
        self._driven_jac_flat = readonly(np.array(
            [[((nj + k) * 6 + i) * nv + cdf.idx_v for i in range(6)] for k, cdf in enumerate(self._compiled_driven)],
            dtype=ip).reshape(nd, 6))

    def _collect_parameters(self):
        keys = sorted({k for e in self.elements for k in e.parameters})
        self.parameters = MappingProxyType({
            k: readonly(np.array([e.parameters.get(k, np.nan) for e in self.elements], dtype=float))
            for k in keys
        })
        tag_keys = sorted({k for e in self.elements for k in e.tags})
        self.tags = MappingProxyType({k: tuple(e.tags.get(k, "") for e in self.elements) for k in tag_keys})

    # ------------------------------------------------------------------ queries
    def index(self, name):
        """Row of element ``name`` in the arrays of :class:`MuscleData`."""
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"no muscle element named {name!r}") from None

    def select(self, **tags):
        """Indices (ndarray of int) of the elements whose tags equal all the given values.

        Example: ``mmodel.select(group="gluteus_maximus", side="r")``.
        """
        mask = np.ones(self.n_elements, dtype=bool)
        for k, v in tags.items():
            if k not in self.tags:
                raise KeyError(f"no tag {k!r}; tags are {sorted(self.tags)}")
            mask &= np.array([t == v for t in self.tags[k]])
        return np.flatnonzero(mask)

    def createData(self):
        """A new :class:`MuscleData` (Pinocchio spelling)."""
        return MuscleData(self)

    def with_wrapping_sides(self, model, sides):
        """A copy with the wrapping sides replaced.

        Parameters
        ----------
        model : pinocchio.Model
            The model this one was compiled against.
        sides : sequence of int, shape (n_wrapped,)
            +1 or -1 per wrapped element, in the order of ``wrap_element`` (a sphere wrap keeps +1).
        """
        sides = np.asarray(sides).astype(int).reshape(-1)
        if sides.shape != (self.n_wrapped,) or not np.all(np.isin(sides, (-1, 1))):
            raise ValueError(f"sides must be {self.n_wrapped} values of +1/-1")
        elements = list(self.elements)
        for iw, ie in enumerate(self.wrap_element):
            e = elements[ie]
            elements[ie] = MuscleElement(e.name, e.points, Wrap(e.wrap.surface, e.wrap.segment, int(sides[iw])),
                                         e.parameters, e.tags)
        return MuscleModel(model, elements, self.surfaces, self.driven_frames)

    # ------------------------------------------------------------------ serialisation
    def to_dict(self):
        """Plain-JSON dictionary of the definitions (see docs/muscle_file_format.md)."""
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "units": "SI: positions and radii in m, angles in rad; parameters as given",
            "model": self.model_name,
            "driven_frames": [d.to_dict() for d in self.driven_frames],
            "surfaces": [c.to_dict() for c in self.surfaces],
            "elements": [e.to_dict() for e in self.elements],
        }

    @classmethod
    def from_dict(cls, d, model):
        """Build from :meth:`to_dict` output (or a parsed JSON file) against ``model``."""
        if d.get("format") != FORMAT_NAME:
            raise ValueError(f"not a muscle path file: format is {d.get('format')!r}, expected {FORMAT_NAME!r}")
        if int(d.get("version", -1)) not in (1, FORMAT_VERSION):
            raise ValueError(f"unsupported muscle path file version {d.get('version')!r} (supported: 1, {FORMAT_VERSION})")
        return cls(
            model,
            [MuscleElement.from_dict(e) for e in d["elements"]],
            [surface_from_dict(c) for c in d.get("surfaces", d.get("cylinders", []))],
            [DrivenFrame.from_dict(f) for f in d.get("driven_frames", [])],
        )

    def __repr__(self):
        return (f"MuscleModel({self.n_elements} elements, {self.n_points} points, {self.n_wrapped} wrapped, "
                f"{len(self.surfaces)} wrapping surfaces, {len(self.driven_frames)} driven frames, nv={self.nv})")


class MuscleData:
    """Work arrays of :func:`muscles.path.compute_paths` for one configuration (world = Pinocchio's).

    Attributes
    ----------
    lengths : ndarray (n_elements,)
        Path lengths, m.
    velocities : ndarray (n_elements,)
        Lengthening velocities dL/dt = -R v, m/s (positive when lengthening).
    moment_arms : ndarray (n_elements, nv)
        R, r_ij = -dL_i/dq_j with q_j the j-th coordinate of Pinocchio's tangent space (velocity
        space v; for a free-flyer the base velocity is in the base's LOCAL frame), m (or
        dimensionless for prismatic coordinates). tau = R^T F.
    point_positions : ndarray (n_points, 3)
        World positions of the path points (numbered element by element), m.
    attachment_positions : ndarray (n_attachments, 3)
        World positions of path points and tangent points (see MuscleModel), m.
    direction_in, direction_out : ndarray (n_attachments, 3)
        World unit direction of the path segment arriving at / leaving each attachment (travel
        from origin to insertion); zero where there is none (origin in, insertion out, T1 out,
        T2 in). At the point before a wrapped segment ``direction_out`` points to T1.
    unit_forces : ndarray (n_attachments, 3)
        direction_out - direction_in: the force the element exerts on the attachment's body per
        newton of tension, world axes. At tangent points it is the pressure on the wrapping surface.
    unit_wrenches : ndarray (n_attachments, 6)
        (force, moment about the body origin) per newton of tension, world axes
        (LOCAL_WORLD_ALIGNED at the body origin). R = sum over attachments of unit_wrench^T J_body.
    tangent_points : ndarray (n_wrapped, 2, 3)
        World T1, T2 (midpoint of the straight segment when not wrapped), m.
    wrapped, inside : ndarray of bool (n_wrapped,)
        Whether the path touches its wrapping surface; whether an end point lies inside it
        (degenerate: see muscles.wrapping).
    wrap_angles : ndarray (n_wrapped,)
        Angle of the arc on the surface: about the cylinder axis (the helix's), or at the sphere's centre, rad.
    body_rotations, body_translations, body_jacobians : ndarray
        (n_bodies, 3, 3), (n_bodies, 3), (n_bodies, 6, nv): world placement and LOCAL_WORLD_ALIGNED
        Jacobian (at the body origin) of every body.
    """

    def __init__(self, mmodel: MuscleModel):
        n, nv, na, nw, nb = mmodel.n_elements, mmodel.nv, mmodel.n_attachments, mmodel.n_wrapped, mmodel.n_bodies
        self.lengths = np.zeros(n)
        self.velocities = np.zeros(n)
        self.moment_arms = np.zeros((n, nv))
        self.point_positions = np.zeros((mmodel.n_points, 3))
        self.attachment_positions = np.zeros((na, 3))
        self.directions = np.zeros((mmodel.n_direction_rows, 3))  # table behind direction_in/out
        self.direction_in = np.zeros((na, 3))
        self.direction_out = np.zeros((na, 3))
        self.unit_wrenches = np.zeros((na, 6))
        self.unit_forces = self.unit_wrenches[:, :3]
        self.segment_lengths = np.zeros(mmodel.n_segments)
        self.tangent_points = np.zeros((nw, 2, 3))
        self.wrapped = np.zeros(nw, dtype=bool)
        self.inside = np.zeros(nw, dtype=bool)
        self.wrap_angles = np.zeros(nw)
        # homogeneous placements (n_bodies, 3, 4); body_rotations / body_translations are views of it
        self._placements = np.zeros((nb, 3, 4))
        self._placements[:, :, :3] = np.eye(3)
        self.body_rotations = self._placements[:, :, :3]
        self.body_translations = self._placements[:, :, 3]
        self.body_jacobians = np.zeros((nb, 6, nv))
        _allocate_work(self, mmodel)
        self._wrench_matrix = sp.csr_matrix(
            (self.unit_wrenches.reshape(-1), mmodel._csr_indices, mmodel._csr_indptr),
            shape=(n, 6 * nb),
        )


def _allocate_work(md, mm):
    """Private work buffers of the vectorised kernel (see MuscleModel._compile_fast_plan)."""
    na, nv, nw, nb, ne = mm.n_attachments, mm.nv, mm.n_wrapped, mm.n_bodies, mm.n_elements
    nd = len(mm._compiled_driven)
    nr = max(na - 1, 0)
    md._w_y = np.zeros((3 * nb, na))
    md._w_rows = np.zeros((nr, 3))          # differences of consecutive attachments
    md._w_rowlen = np.zeros(nr)
    md._w_rowdir = np.zeros((na, 3))        # unit directions per row (row na - 1 stays zero)
    md._w_tmp1 = np.zeros(na)
    md._w_skew = np.zeros((nb, 9))
    md._w_jlin = np.zeros((nb, 3, nv))
    md._w_jworld = np.zeros((6, nv + nd))
    ns = ne * mm._n_slots
    md._w_att3 = [np.zeros((na, 3)) for _ in range(5)]
    md._w_slot3 = [np.zeros((ns, 3)) for _ in range(5)]
    md._w_slot_l = np.zeros((ns, 6))
    md._w_slot_p = np.zeros((ns, nv + nd))
    md._w_rext = np.zeros((ne, nv + nd))
    md._w_wrap = _WrapWork(nw, mm._n_cyl) if nw else None
    ns = int(mm._wrap_sphere_index.size)
    md._w_sphere = _SphereWork(ns, mm.wrap_radius[mm._wrap_sphere_index]) if ns else None
    md._w_coef = np.zeros((nd, 1, 6))
    # compiled kernel (muscles._kernels): per cylinder [A | t] and [A^T | -A^T t]; one wrap's results
    md._k_cyl = np.zeros((mm._n_cyl, 2, 3, 4))
    md._k_wrap = np.zeros(13)
    md._k_v = np.zeros(nv)


class _WrapWork:
    """Buffers of the wrapping step of compute_paths for n wrapped segments over nc cylinders."""

    def __init__(self, n, nc):
        self.minv = np.zeros((nc, 3, 4))     # cylinder -> world
        self.mfwd = np.zeros((nc, 3, 4))     # world -> cylinder
        self.xh = np.ones((4, 2 * n))        # P, Q world, homogeneous columns
        self.y = np.zeros((3 * nc, 2 * n))
        self.pq = np.zeros((3, 2, n))
        self.tuh = np.zeros((4, 4, n))       # T1, T2, u1, u2 (cylinder coordinates), homogeneous
        self.tuh[3, :2] = 1.0
        self.world = np.zeros((3 * nc, 4 * n))
        self.core = _CoreWork(n)
        self.core.tu = self.tuh[:3]


class _SphereWork:
    """Buffers of the sphere wraps' step of compute_paths (numpy kernel) for ns sphere-wrapped segments."""

    def __init__(self, ns, radius):
        self.core = _CoreWork(ns)
        self.pq = np.zeros((3, 2, ns))        # P, Q in each segment's basis (third coordinate 0)
        self.radius = np.ascontiguousarray(radius, dtype=float)
        self.radius_sq = self.radius * self.radius
        self.side = np.ones(ns)
        self.side_pq = np.stack([self.side, -self.side])


def save_muscle_model(mmodel: MuscleModel, path):
    """Write the definitions of ``mmodel`` to a JSON file (docs/muscle_file_format.md)."""
    Path(path).write_text(json.dumps(mmodel.to_dict(), indent=1) + "\n")


def load_muscle_model(path, model) -> MuscleModel:
    """Read a JSON muscle path file and compile it against the Pinocchio ``model``."""
    with open(path) as fh:
        d = json.load(fh)
    return MuscleModel.from_dict(d, model)
