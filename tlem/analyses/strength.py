"""Maximal isometric joint moments (thesis ch. 4 eq. 9-10).

Every element with a moment arm about the coordinate, at full activation (a = 1) and f(v) = 1,
gives ``r F``; the moment in the coordinate's positive direction (``pos``, e.g. knee flexion) is the
sum over the elements whose moment arm is positive, the negative-direction moment (``neg``) the
magnitude of the sum over those with a negative moment arm. ``active`` uses the contractile force
F_max f(l) cos(alpha) only; ``total`` adds each agonist's passive force F_pe (as thesis ch. 4.2.2:
F_mus = F_ce + F_pe of the contributing elements; antagonists' passive forces are not subtracted).

Default postures reproduce the conditions stated under thesis ch. 4 Figure 2: the other joints in
the initial (neutral) position, except hip rotation, determined at 60 degrees hip flexion and
90 degrees knee flexion (Cahalan et al. 1989), and knee flexion-extension, determined with the hip
flexed 90 degrees (the seated position of the in vivo studies).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muscles.hill import N_PER_CM2, muscle_forces
from tlem.analyses.moment_arms import check_coordinate
from tlem.errors import TlemError
from tlem.model.defaults import DEFAULT_STRENGTH_SIGMA_N_CM2

# thesis ch. 4 Figure 2 caption: postures of the non-varying joints (degrees), per swept joint.
# The words for a coordinate's positive and negative moment (pos / neg), for reports and plots.
LABELS = {
    "hip_flexion": ("flexion", "extension"),
    "hip_adduction": ("adduction", "abduction"),
    "hip_rotation": ("internal rotation", "external rotation"),
    "knee_angle": ("flexion", "extension"),
    "ankle_angle": ("dorsiflexion", "plantar flexion"),
    "subtalar_angle": ("inversion", "eversion"),
    # the trunk on the pelvis (tlem.model.skeleton: flexion axis z, then x, then y, as the right hip's)
    "lumbar_extension": ("extension", "flexion"),
    "lumbar_bending": ("bending to the right", "bending to the left"),
    "lumbar_rotation": ("rotation to the left", "rotation to the right"),
}


#: LABELS by coordinate name (``hip_flexion_r``, ``lumbar_extension``): what the writers read
DIRECTION_WORDS = {
    name: words
    for base, words in LABELS.items()
    for name in ((base,) if base.startswith("lumbar") else (f"{base}_r", f"{base}_l"))
}


def without_side(coordinate: str) -> str:
    """``hip_flexion_r`` -> ``hip_flexion``; a coordinate of no side (``lumbar_extension``) as it is."""
    return coordinate[:-2] if coordinate.endswith(("_r", "_l")) else coordinate


def direction_words(coordinate: str) -> tuple[str, str]:
    """The words of a coordinate's positive and negative directions (:data:`LABELS`), with or without its side."""
    return LABELS[without_side(coordinate)]


DEFAULT_POSTURES = {
    "hip_flexion": {},
    "hip_adduction": {},
    "hip_rotation": {"hip_flexion": 60.0, "knee_angle": 90.0},
    "knee_angle": {"hip_flexion": 90.0},
    "ankle_angle": {},
    "subtalar_angle": {},
}
DEFAULT_SIGMA_N_CM2 = DEFAULT_STRENGTH_SIGMA_N_CM2  # thesis ch. 4.2.2 (tlem.model.defaults)


def default_posture(coordinate: str) -> dict[str, float]:
    base, side = without_side(coordinate), coordinate[-1]
    return {f"{k}_{side}": v for k, v in DEFAULT_POSTURES.get(base, {}).items()}


@dataclass
class StrengthCurve:
    """Maximal isometric moments (N·m, magnitudes >= 0) of one coordinate over its angles (deg)."""

    coordinate: str
    angles_deg: np.ndarray
    pos_active: np.ndarray
    pos_total: np.ndarray
    neg_active: np.ndarray
    neg_total: np.ndarray
    posture_deg: dict
    sigma_n_cm2: float
    lengthening_m: dict
    contributions: dict | None = None  # element -> (moment arm m, active N·m, total N·m) at one angle

    def peak(self, which: str) -> tuple[float, float]:
        values = getattr(self, which)
        k = int(np.argmax(values))
        return float(values[k]), float(self.angles_deg[k])


def strength_curve(
    model,
    coordinate: str,
    angles_deg: np.ndarray,
    at: dict[str, float] | None = None,
    sigma_n_cm2: float = DEFAULT_SIGMA_N_CM2,
    patellar: float = 0.0,
    achilles: float = 0.0,
    contributions_at: float | None = None,
    muscles=None,
    hill_parameters=None,
    passive: dict | None = None,
) -> StrengthCurve:
    """Maximal isometric moment curves of ``coordinate`` (see the module docstring).

    ``at`` (degrees) overrides or extends the default posture of the thesis's Figure 2;
    ``patellar``/``achilles`` lengthen those tendons (m). ``muscles`` (a
    :class:`tlem.model.muscle_set.TlemMuscles` on the model's skeleton) and ``hill_parameters``
    (:class:`muscles.hill.HillParameters`, one row per element of ``muscles``) replace the model's own,
    e.g. for a scenario (weakness, transfer: :mod:`tlem.analyses.scenarios`). ``passive`` (keywords
    ``strain``, ``pe_sh``, ``pe_xm`` of :func:`muscles.hill.passive_force`) sets the passive element, e.g.
    ``tlem.analyses.passive_moments.passive_element(run_settings)`` so that it is the gait run's; None is
    the thesis's (mtu strain, PEsh 4, PExm 0.4), the default of ``RunSettings``.
    """
    column = check_coordinate(model, coordinate)
    if coordinate in (at or {}):  # it is swept: a fixed value would be dropped unseen
        raise TlemError(f"--at {coordinate}: that is the coordinate the curve sweeps; --at fixes the others")
    posture = default_posture(coordinate)
    posture.update(at or {})
    for name in posture:
        check_coordinate(model, name)
    mu = muscles if muscles is not None else model.muscles
    params = hill_parameters if hill_parameters is not None else mu.hill_parameters()
    if params.n_elements != len(mu.names):
        raise ValueError(f"hill_parameters has {params.n_elements} elements, the muscle set {len(mu.names)}")
    params = params.with_tendon_lengthening(mu.tendon_lengthening(patellar, achilles))
    sigma = sigma_n_cm2 * N_PER_CM2
    passive = dict(passive or {})
    if set(passive) - {"strain", "pe_sh", "pe_xm"}:
        raise ValueError(f"passive takes strain, pe_sh, pe_xm; got {', '.join(sorted(passive))}")
    n = len(angles_deg)
    out = {k: np.zeros(n) for k in ("pos_active", "pos_total", "neg_active", "neg_total")}
    contributions = None
    for k, angle in enumerate(angles_deg):
        q = model.configuration({**posture, coordinate: float(angle)}, degrees=True)
        lengths, _, arms = mu.kinematics(q)
        r = arms[:, column]
        forces = muscle_forces(params, lengths, sigma, **passive)
        active = r * forces["f_act_max"]
        total = r * (forces["f_act_max"] + forces["f_pe"])
        pos, neg = r > 0, r < 0
        out["pos_active"][k] = active[pos].sum()
        out["pos_total"][k] = total[pos].sum()
        out["neg_active"][k] = -active[neg].sum()
        out["neg_total"][k] = -total[neg].sum()
        if contributions_at is not None and np.isclose(angle, contributions_at):
            contributions = {
                mu.names[i]: (float(r[i]), float(active[i]), float(total[i])) for i in np.flatnonzero(r != 0)
            }
    if contributions_at is not None and contributions is None:
        q = model.configuration({**posture, coordinate: float(contributions_at)}, degrees=True)
        lengths, _, arms = mu.kinematics(q)
        r = arms[:, column]
        forces = muscle_forces(params, lengths, sigma, **passive)
        contributions = {
            mu.names[i]: (
                float(r[i]),
                float(r[i] * forces["f_act_max"][i]),
                float(r[i] * (forces["f_act_max"][i] + forces["f_pe"][i])),
            )
            for i in np.flatnonzero(r != 0)
        }
    return StrengthCurve(
        coordinate,
        np.asarray(angles_deg, float),
        **out,
        posture_deg=posture,
        sigma_n_cm2=sigma_n_cm2,
        lengthening_m={"patellar": patellar, "achilles": achilles},
        contributions=contributions,
    )


def joint_range_deg(model, coordinate: str, step: float = 2.0) -> np.ndarray:
    info = model.coordinates[check_coordinate(model, coordinate)]
    lo, hi = np.rad2deg(info.range)
    return np.arange(np.ceil(lo), np.floor(hi) + 1e-9, step)
