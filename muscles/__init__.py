"""A muscle layer for any Pinocchio model.

Via-point paths wrapping over cylinders and spheres, attached to frames, Hill-type elements, moment arms, per-frame
load sharing with ProxSuite and joint contact forces. This package knows nothing of TLEM and never
imports :mod:`tlem`.
"""

from .coupling import DrivenFrame, compute_driven_frame
from .definitions import Cylinder, MuscleElement, PathPoint, Sphere, Wrap
from .ligaments import LigamentParameters, ligament_element, ligament_force
from .model import MuscleData, MuscleModel, load_muscle_model, save_muscle_model
from .path import (
    PathBatch,
    compute_lengths,
    compute_paths,
    compute_paths_batch,
    infer_wrapping_sides,
    resolve_wrapping_sides,
    wrap_arc,
)
from .wrapping import choose_wrapping_side, sphere_basis, wrap_cylinder
