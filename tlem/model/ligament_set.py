"""The hip capsule ligaments of TLEM 2.0 on the passive line elements of :mod:`muscles.ligaments`.

TLEM 2.0's Table A4 (``tlem/data/tlem2/ligament_points.csv``) gives the capsule as 11 lines per side:
ischiofemoral 1-2, iliofemoral medial (inferior arm) 1-3, iliofemoral lateral (superior arm) 1-3,
pubofemoral 1-3, each from a pelvis point to a femur point. They are built per side as
:mod:`tlem.model.muscle_set` builds the muscles (names ``<line>_<side>``, points in the segments'
body frames, left side mirrored z -> -z). Straight, most lines would cut through the femoral head
(their closest approach to the hip centre is 15-20 mm in extension, inside the ~23.5 mm head), so
each line's path is the geodesic over the head's sphere about the hip centre (:class:`TlemLigaments`,
:func:`sphere_geodesic`). The lines are also a :class:`muscles.MuscleModel` with a cylinder per line,
fixed in the femur, through the hip centre, normal to the plane of the line's attachments and the hip
centre in the neutral posture: there its shortest path is the sphere's geodesic exactly, which sets the
slack lengths, and the model's attachment rows carry the loads; away from the neutral plane the cylinder
is not the sphere (up to 15 cm too long in deep flexion), so its paths are not used.
``tests/test_ligaments_tlem.py`` compares the two. The head's radius
is the distance from the hip centre to the nearest capsule attachment (on the acetabular rim, i.e.
on the head) less 1 mm, so that no attachment lies inside: 22.4 mm on TLEM 2.0 (a sphere fitted to
the femur mesh's head has 23.5 mm).

Parameters (every choice and its source in ``docs/decisions.md``):

* **stiffness** k (N per unit strain) = E A of the whole ligament from Schleifenbaum et al. 2016
  (PLoS One 11(9):e0163306, abstract: secant elastic modulus and cross section per ligament), shared
  equally by the dataset's lines of that ligament;
* **slack length** = the line's length in the model's neutral posture (hip 0/0/0) divided by
  (1 + reference strain) (the strain there), reference strain 0 by default: the capsular ligaments are recruited
  towards the limits of the range of motion, not in mid-range (van Arkel et al. 2015, Bone Joint J
  97-B:484-491), and tighten in extension and external rotation (their lines lengthen there, checked
  in ``tests/test_ligaments_tlem.py``); no quantitative reference strain of the hip capsule in
  neutral standing was found;
* **transition strain** 2 eps_l = 0.06 (Blankevoort & Huiskes 1991, J Biomech Eng 113:263-269).

The slack lengths are set on the model they belong to (generic or scaled), so scaling does not
pre-strain them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from muscles import (Cylinder, MuscleData, MuscleModel, PathPoint, Wrap, compute_lengths, compute_paths,
                     resolve_wrapping_sides)
from muscles.ligaments import TRANSITION_STRAIN, LigamentParameters, ligament_element
from tlem.model.muscle_set import ElementPaths, body_name
from tlem.model.skeleton import MIRROR, SIDES, Skeleton

# The capsule lines of Table A4 (the ligament of the head of the femur lies inside the joint, and the
# knee ligaments are not hip capsule).
CAPSULE = ("ischiofemoral", "iliofemoral_medial", "iliofemoral_lateral", "pubofemoral")

# E (N/mm^2) and A (mm^2) per ligament, mean of cadaver specimens: Schleifenbaum S, Prietzel T, Hadzic S,
# et al. 2016, PLoS One 11(9):e0163306, abstract (secant elastic modulus; cross section): iliofemoral
# 48.8 N/mm^2, 53.5 mm^2; ischiofemoral 37.5 N/mm^2, 19.2 mm^2; pubofemoral 49.0 N/mm^2, 15.2 mm^2.
# Their iliofemoral specimens are the whole ligament, so its E A is shared by both arms' lines.
SCHLEIFENBAUM_2016 = {"iliofemoral": (48.8, 53.5), "ischiofemoral": (37.5, 19.2), "pubofemoral": (49.0, 15.2)}
REFERENCE_STRAIN = 0.0  # strain at the neutral posture (see the module doc)
HEAD_CLEARANCE_M = 0.001  # the nearest attachment lies this far outside the femoral head's sphere


def ligament_of(line: str) -> str:
    """``iliofemoral_medial_2`` -> ``iliofemoral``: the ligament (of Schleifenbaum's table) of a line."""
    return line.split("_")[0]


def capsule_lines(dataset) -> list:
    """The dataset's capsule lines (:class:`tlem.model.dataset.Ligament`), in table order."""
    return [lig for lig in dataset.ligaments if lig.name.rsplit("_", 1)[0] in CAPSULE]


def line_stiffness(lines) -> dict[str, float]:
    """k (N per unit strain) of every line: its ligament's E A shared equally by that ligament's lines."""
    count: dict[str, int] = {}
    for lig in lines:
        count[ligament_of(lig.name)] = count.get(ligament_of(lig.name), 0) + 1
    return {lig.name: SCHLEIFENBAUM_2016[ligament_of(lig.name)][0] * SCHLEIFENBAUM_2016[ligament_of(lig.name)][1]
            / count[ligament_of(lig.name)] for lig in lines}


def femoral_head_radius(model: Skeleton, lines) -> float:
    """The head's radius for the wrapping: hip centre to the nearest capsule attachment, less 1 mm (m)."""
    centre = model.joint_centres()["hip_r"]
    nearest = min(np.linalg.norm(p.position - centre["pelvis" if p.segment == "pelvis" else "femur_r"])
                  for lig in lines for p in lig.points)
    return float(nearest - HEAD_CLEARANCE_M)


def head_cylinders(model: Skeleton, points, keys, radius: float) -> list[Cylinder]:
    """Per line a cylinder in the femur through the hip centre, normal to the plane of its attachments
    and the hip centre in the neutral posture (see the module doc)."""
    pm = model.pin_model
    data = pm.createData()
    pin.framesForwardKinematics(pm, data, model.neutral_configuration())
    centres = model.joint_centres()
    cylinders = []
    for (name, side), pts in zip(keys, points):
        femur = data.oMf[pm.getFrameId(f"femur_{side}")]
        centre_femur = centres[f"hip_{side}"][f"femur_{side}"]
        c = femur.act(centre_femur)
        p, q = (data.oMf[pm.getFrameId(pt.frame)].act(pt.position) - c for pt in (pts[0], pts[-1]))
        normal = np.cross(p, q)
        cylinders.append(Cylinder(name=f"femoral_head_{name}_{side}", frame=f"femur_{side}", centre=centre_femur,
                                  axis=femur.rotation.T @ (normal / np.linalg.norm(normal)), radius=radius))
    return cylinders


def build_ligament_model(model: Skeleton, reference_strain: float | dict[str, float] = REFERENCE_STRAIN,
                         stiffness_scale: float = 1.0) -> MuscleModel:
    """The 22 capsule lines (11 per side) compiled against the skeleton's ``pin_model``, each wrapping
    over the femoral head; slack lengths from the neutral posture of this skeleton (``reference_strain``
    there: one value for every line, or per ligament, e.g. ``{"iliofemoral": 0.1}``, the others 0);
    ``stiffness_scale`` multiplies every line's stiffness (a what-if for the validation page)."""
    lines = capsule_lines(model.dataset)
    stiffness = {name: stiffness_scale * k for name, k in line_stiffness(lines).items()}
    if isinstance(reference_strain, dict):
        unknown = set(reference_strain) - set(SCHLEIFENBAUM_2016)
        if unknown:
            raise ValueError(f"reference_strain: no ligament named {sorted(unknown)}; the capsule has "
                             f"{sorted(SCHLEIFENBAUM_2016)}")
        strain_of = {lig.name: float(reference_strain.get(ligament_of(lig.name), 0.0)) for lig in lines}
    else:
        strain_of = {lig.name: float(reference_strain) for lig in lines}
    pin_model = model.pin_model
    points, keys = [], []
    for side in SIDES:
        m = np.eye(3) if side == "r" else MIRROR
        for lig in lines:
            points.append([PathPoint(frame=body_name(p.segment, side), position=m @ p.position) for p in lig.points])
            keys.append((lig.name, side))
    cylinders = head_cylinders(model, points, keys, femoral_head_radius(model, lines))

    def elements(slack):
        return [ligament_element(f"{name}_{side}", pts, slack_length=s, stiffness=stiffness[name],
                                 transition_strain=TRANSITION_STRAIN, wrap=Wrap(cyl.name, segment=0, side=0),
                                 tags={"ligament": ligament_of(name), "line": name.rsplit("_", 1)[0], "side": side})
                for (name, side), pts, s, cyl in zip(keys, points, slack, cylinders)]

    neutral_q = model.neutral_configuration()
    provisional = resolve_wrapping_sides(MuscleModel(pin_model, elements(np.ones(len(keys))), cylinders),
                                         pin_model, neutral_q)
    neutral = compute_lengths(provisional, MuscleData(provisional), pin_model, pin_model.createData(), neutral_q).copy()
    strain = np.array([strain_of[name] for name, _ in keys])
    return resolve_wrapping_sides(MuscleModel(pin_model, elements(neutral / (1.0 + strain)), cylinders),
                                  pin_model, neutral_q)


def sphere_geodesic(p: np.ndarray, q: np.ndarray, radius: float):
    """Shortest paths from P to Q around a sphere at the origin (vectorised over lines).

    p, q: (n, 3), the ends relative to the sphere's centre, m, outside the sphere. Returns the lengths (n,) m
    and the unit directions (n, 3) at P toward the path (to the tangent point, or to Q when the straight
    segment clears the sphere). The path lies in the plane of the centre, P and Q: tangent from P, great-circle
    arc, tangent to Q, wrapped when the angle between P and Q exceeds the two tangent angles (C1 there).
    """
    dp, dq = np.linalg.norm(p, axis=1), np.linalg.norm(q, axis=1)
    ph, qh = p / dp[:, None], q / dq[:, None]
    cos_g = np.clip(np.einsum("ij,ij->i", ph, qh), -1.0, 1.0)
    alpha_p = np.arccos(np.clip(radius / dp, -1.0, 1.0))
    alpha_q = np.arccos(np.clip(radius / dq, -1.0, 1.0))
    theta = np.arccos(cos_g) - alpha_p - alpha_q
    wrapped = theta > 0.0
    chord = q - p
    straight_length = np.linalg.norm(chord, axis=1)
    lengths = np.where(wrapped, np.sqrt(np.maximum(dp**2 - radius**2, 0.0))
                       + np.sqrt(np.maximum(dq**2 - radius**2, 0.0)) + radius * np.maximum(theta, 0.0),
                       straight_length)
    e2 = qh - cos_g[:, None] * ph  # in the plane, normal to P, toward Q
    n2 = np.linalg.norm(e2, axis=1)
    # Q opposite P (every plane through both is a geodesic's): any normal to P
    fallback = np.cross(ph, np.where(np.abs(ph[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]]))
    e2 = np.where(n2[:, None] > 1e-12, e2 / np.maximum(n2, 1e-300)[:, None],
                  fallback / np.linalg.norm(fallback, axis=1)[:, None])
    tangent = radius * (np.cos(alpha_p)[:, None] * ph + np.sin(alpha_p)[:, None] * e2)
    towards = np.where(wrapped[:, None], tangent - p, chord)
    directions = towards / np.linalg.norm(towards, axis=1)[:, None]
    return lengths, directions


@dataclass
class TlemLigaments(ElementPaths):
    """The hip capsule carried by a :class:`tlem.model.build.TlemModel` as ``model.ligaments``: ``mmodel``
    holds the 22 lines (all tagged ``kind = "ligament"``), its per-line cylinders set the slack lengths in
    the neutral posture (where each cylinder's path is the sphere's exactly).

    Every path over the femoral head is the head sphere's geodesic (:func:`sphere_geodesic`), not the
    cylinder's: a cylinder stands for the sphere only in the plane it was set in, and away from it (deep
    flexion with abduction or rotation) its paths went round the far side or met ends inside it, with
    capsule moments of hundreds of N·m (up to 330 N·m at 80-90 deg flexion, found 15 Dec 2026). The hip is a
    ball joint about the sphere's centre, so the head and the femoral end of each line are one rigid body:
    the line's pull on the femur (at its femoral end and on the head, through the centre) has the same
    resultant and the same moment as the opposite of its pull on the pelvis applied to the femur at the
    pelvic end. That pair gives the moment arms and the loads on the bodies (``unit_wrenches`` of the first
    and last attachment rows of each line, zero on its tangent rows). ``tests/test_ligaments_tlem.py``
    checks lengths, moment arms (finite differences) and loads (RNEA).
    """

    def __post_init__(self):
        super().__post_init__()
        mm, pm = self.mmodel, self.pin_model
        start = np.asarray(mm.element_attachment_start)
        self._first, self._last = start[:-1], start[1:] - 1
        cylinders = {c.name: c for c in mm.surfaces}
        frames, centres, radii, femur_end = [], [], [], []
        for e in mm.elements:
            cyl = cylinders[e.wrap.surface]
            ends = (e.points[0].frame, e.points[-1].frame)
            if cyl.frame not in ends or ends[0] == ends[1]:
                raise ValueError(f"capsule line {e.name}: one end must lie in the head's frame {cyl.frame}")
            femur_end.append(ends.index(cyl.frame))
            frames.append(pm.getFrameId(cyl.frame))
            centres.append(np.asarray(cyl.centre, float))
            radii.append(float(cyl.radius))
        if np.ptp(radii) > 1e-12:
            raise ValueError("capsule lines: one head radius expected")
        self._radius = radii[0]
        self._head_frames, self._head_of = np.unique(frames, return_inverse=True)  # one head per side
        self._centres = np.array(centres)
        femur_end = np.array(femur_end)
        self._femur_row = np.where(femur_end == 1, self._last, self._first)
        self._pelvis_row = np.where(femur_end == 1, self._first, self._last)
        self._femur_body = mm.attachment_body[self._femur_row]
        self._pelvis_body = mm.attachment_body[self._pelvis_row]

    def paths(self, q: np.ndarray, v: np.ndarray | None = None) -> MuscleData:
        """The lines at (q, v) over the head's sphere: this object's MuscleData with ``lengths``, ``velocities``,
        ``moment_arms`` and ``unit_wrenches`` from the geodesic (body placements and Jacobians as computed by
        :func:`muscles.compute_paths`; tangent points and flags of the cylinders, not used)."""
        pm, data = self.pin_model, self._data
        md = compute_paths(self.mmodel, self._mdata, pm, data, q, v)
        pin.updateFramePlacements(pm, data)
        heads = [data.oMf[int(f)] for f in self._head_frames]
        rotation = np.array([h.rotation for h in heads])[self._head_of]
        translation = np.array([h.translation for h in heads])[self._head_of]
        centre = np.einsum("eij,ej->ei", rotation, self._centres) + translation
        ends = md.attachment_positions
        pelvic = ends[self._pelvis_row]
        lengths, u = sphere_geodesic(pelvic - centre, ends[self._femur_row] - centre, self._radius)
        md.lengths[:] = lengths
        md.unit_wrenches[:] = 0.0
        for rows, bodies, sign in ((self._pelvis_row, self._pelvis_body, 1.0),
                                   (self._femur_row, self._femur_body, -1.0)):
            md.unit_wrenches[rows, :3] = sign * u
            # both forces act at the pelvic end (the pair of the class docstring), moments about each body's origin
            md.unit_wrenches[rows, 3:] = np.cross(pelvic - md.body_translations[bodies], sign * u)
        # generalised force of a unit tension: the two wrenches through their bodies' Jacobians
        jac = md.body_jacobians
        arms = (np.einsum("ek,ekv->ev", md.unit_wrenches[self._pelvis_row], jac[self._pelvis_body])
                + np.einsum("ek,ekv->ev", md.unit_wrenches[self._femur_row], jac[self._femur_body]))
        md.moment_arms[:] = arms
        md.velocities[:] = 0.0 if v is None else -arms @ np.asarray(v, float)
        return md

    def lengths(self, q: np.ndarray) -> np.ndarray:
        return self.paths(q).lengths.copy()

    def kinematics(self, q: np.ndarray, v: np.ndarray | None = None):
        md = self.paths(q, v)
        return md.lengths.copy(), md.velocities.copy(), md.moment_arms.copy()

    def parameters(self) -> LigamentParameters:
        return LigamentParameters.from_model(self.mmodel)
