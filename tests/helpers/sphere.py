"""The shortest path around a sphere from the angles at its centre: an implementation independent of
muscles.wrapping (which builds it as a cylinder wrap in the plane of the centre and the two points)."""

from __future__ import annotations

import numpy as np


def sphere_path_length(p, q, centre, radius) -> tuple[float, bool]:
    """(length m, wrapped) of the shortest path from P to Q around the sphere: straight when the chord clears the
    sphere, else tangent + great-circle arc + tangent (angle at the centre minus the two tangent angles)."""
    a, b = np.asarray(p, float) - centre, np.asarray(q, float) - centre
    da, db = np.linalg.norm(a), np.linalg.norm(b)
    gamma = np.arccos(np.clip(a @ b / (da * db), -1.0, 1.0))
    arc = gamma - np.arccos(radius / da) - np.arccos(radius / db)
    if arc <= 0.0:
        return float(np.linalg.norm(b - a)), False
    return float(np.sqrt(da**2 - radius**2) + np.sqrt(db**2 - radius**2) + radius * arc), True
