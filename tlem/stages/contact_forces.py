"""Joint contact forces: the muscle forces, ground reactions, gravity and inertia through RNEA.

Per frame the solved muscle forces become loads on the bodies (:func:`muscles.reactions.muscle_loads`,
the patella held by its patellar ligament, a rigid link to the tibial tuberosity), and so do the hip
capsule ligaments' forces when the run has them (``RunSettings.hip_ligaments``); with the ground
reactions they enter Pinocchio's RNEA, whose joint forces ``data.f`` are the forces of the proximal
on the distal segment at the hip, knee (tibiofemoral) and ankle joints, in the distal segment's
frame. The patellofemoral force is the femur's force on the patella (patella frame); the physeal
moment is r x F_hip, r from the hip centre to midway between it and the greater trochanter (femur
frame, thesis ch. 6.2.6). The generalised forces left after the muscles (``remaining``) must equal
the reserves on the balanced coordinates: the pipeline checks it every frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from muscles import MuscleData
from muscles.reactions import RigidLink, muscle_loads
from tlem.model.build import TlemModel
from tlem.model.defaults import CONTACT_JOINTS
from tlem.model.muscle_set import TlemMuscles
from tlem.stages.inverse_dynamics import GroundReaction, InverseDynamicsResult, ground_reaction_forces
from tlem.stages.muscle_solve import LigamentLoads, MusclePaths

_RNEA_JOINTS = {  # name -> (Pinocchio joint whose data.f is the reaction, distal body); the patellofemoral is not one
    "hip": ("hip_rotation", "femur"),
    "knee": ("knee_angle", "tibia"),
    "ankle": ("ankle_angle", "talus"),
}


@dataclass
class ContactForces:
    """forces: name -> (n, 3) N (``<joint>_<side>``, ``physeal_moment_<side>`` N·m) or (n,) N
    (``patellar_ligament_<side>``); remaining: (n, nv) N·m, generalised forces not produced by the muscles."""

    forces: dict[str, np.ndarray]
    remaining: np.ndarray


def patellar_links(model: TlemModel) -> list[RigidLink]:
    """The patellar ligaments: rigid links from each driven patella to its tibial tuberosity."""
    return [
        RigidLink(f"patella_{s}_driven", c.ligament_patella, f"tibia_{s}", c.ligament_tibia)
        for s, c in model.patella.items()
    ]


def joint_contact_forces(
    model: TlemModel,
    muscles: TlemMuscles,
    paths: MusclePaths,
    dynamics: InverseDynamicsResult,
    muscle_forces: np.ndarray,
    reactions: list[GroundReaction],
    progress=None,
    ligaments: LigamentLoads | None = None,
) -> ContactForces:
    """Contact forces of every frame (see the module doc); ``muscle_forces`` (n, m) N, rows of ``paths``;
    ``progress()`` is called once per frame. ``ligaments``: passive line elements (the hip capsule) whose
    forces load the bodies as the muscles' do (their generalised forces then leave ``remaining``). Where ``paths``
    kept no unit wrenches (:func:`tlem.stages.muscle_solve.muscle_paths`), each frame's are computed again at the
    dynamics' (q, v), the configurations the paths were computed at: the same numbers, a frame's memory at a time."""
    pm = model.pin_model
    data = pm.createData()
    mdata = MuscleData(muscles.mmodel) if paths.unit_wrenches is not None else None
    ldata = None if ligaments is None else MuscleData(ligaments.mmodel)
    n = len(dynamics.q)
    links = patellar_links(model)
    contact = {}
    for s in "rl":
        for joint in CONTACT_JOINTS:
            contact[f"{joint}_{s}"] = np.zeros((n, 3))
        contact[f"patellar_ligament_{s}"] = np.zeros(n)
        contact[f"physeal_moment_{s}"] = np.zeros((n, 3))
    remaining = np.zeros((n, pm.nv))
    joint_ids = {
        f"{j}_{s}": pm.getJointId(f"{pin_joint}_{s}") for j, (pin_joint, _) in _RNEA_JOINTS.items() for s in "rl"
    }
    gt = model.dataset.landmarks["femur"]["greater_trochanter"]
    centres = model.joint_centres()
    patella_body = {s: muscles.mmodel.body_names.index(f"patella_{s}_driven") for s in "rl"}
    # physeal lever, femur frame (thesis ch. 6.2.6): from the hip centre to midway to the greater trochanter
    lever = {
        s: 0.5 * ((gt if s == "r" else gt * np.array([1, 1, -1])) - centres[f"hip_{s}"][f"femur_{s}"]) for s in "rl"
    }
    for k in range(n):
        if progress is not None:
            progress()
        pin.forwardKinematics(pm, data, dynamics.q[k])
        if paths.unit_wrenches is None:
            mdata = muscles.paths(dynamics.q[k], dynamics.v[k])  # muscles' own MuscleData, this frame's paths
        else:
            mdata.unit_wrenches[:] = paths.unit_wrenches[k]
            mdata.body_rotations[:] = paths.body_rotations[k]
            mdata.body_translations[:] = paths.body_translations[k]
        loads = muscle_loads(muscles.mmodel, mdata, pm, data, dynamics.q[k], muscle_forces[k], links)
        fext = ground_reaction_forces(model, data, reactions, k)
        fext = [a + b for a, b in zip(fext, loads.fext, strict=False)]
        if ligaments is not None:
            ldata.unit_wrenches[:] = ligaments.unit_wrenches[k]
            ldata.body_rotations[:] = ligaments.body_rotations[k]
            ldata.body_translations[:] = ligaments.body_translations[k]
            passive = muscle_loads(ligaments.mmodel, ldata, pm, data, dynamics.q[k], ligaments.forces[k])
            fext = [a + b for a, b in zip(fext, passive.fext, strict=False)]
        remaining[k] = pin.rnea(pm, data, dynamics.q[k], dynamics.v[k], dynamics.a[k], fext) - loads.tau_driven
        for name, jid in joint_ids.items():
            # data.f[j]: force of the parent on the child subtree, joint frame = distal body's axes
            contact[name][k] = data.f[jid].linear
        for s in "rl":
            patella_name = f"patella_{s}_driven"
            contact[f"patellar_ligament_{s}"][k] = loads.link_tension[patella_name]
            # patellofemoral: force of the femur on the patella, in the patella frame
            b = patella_body[s]
            contact[f"patellofemoral_{s}"][k] = mdata.body_rotations[b].T @ loads.hinge_force[patella_name]
    for s in "rl":
        contact[f"physeal_moment_{s}"] = np.cross(lever[s], contact[f"hip_{s}"])
    return ContactForces(contact, remaining)
