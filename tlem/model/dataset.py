"""Typed access to the converted TLEM 2.0 dataset (``tlem/data/tlem2``).

The files are written by ``scripts/convert_tlem2.py`` from the TLEM 2.0 tables (Carbone et al.,
J Biomech 48:734-741, 2015; EUPL-1.2). Everything is in SI units and in the right-side segment
frames of TLEM 2.0 (ISB-like: x anterior, y superior, z to the right), except that pelvis points
are relative to the mid-ASIS point, and the head-arms-trunk (``hat``) frame has its origin at the
lumbar joint centre. The left side is made by mirroring in :mod:`tlem.model.skeleton`, not stored.

>>> from tlem.model.dataset import load_dataset
>>> ds = load_dataset()
>>> len(ds.elements), len(ds.parts), len(ds.cylinders)
(166, 55, 4)
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

DATA_DIR = Path(str(resources.files("tlem") / "data" / "tlem2"))


@dataclass(frozen=True)
class PathPoint:
    """One point of a muscle or ligament path, fixed in ``segment`` at ``position`` (m)."""

    type: str  # "origin", "via" or "insertion"
    segment: str
    position: np.ndarray


@dataclass(frozen=True)
class MuscleElement:
    """A muscle-tendon element (Table A3 path + Table A7 architecture), right side.

    Attributes
    ----------
    name: snake-case name without side, e.g. ``gluteus_medius_anterior_3``.
    part: snake-case muscle part, e.g. ``gluteus_medius_anterior``.
    points: ordered origin, via points, insertion.
    fibre_length: nominal fibre length (m), Table A7.
    tendon_slack_length: tendon slack length (m), Table A7.
    pennation: nominal pennation angle (rad).
    pcsa: physiological cross-sectional area (m^2).
    mass: element mass (kg): the part's Table 1 mass shared by PCSA x fibre length.
    cylinder: name of its wrapping surface: the cylinder of its group (DESIGN §4.1) or one a path refinement
        adds (a cylinder of ``Dataset.cylinders`` or a sphere of ``Dataset.spheres``), or "".
    """

    name: str
    part: str
    index: int
    points: tuple[PathPoint, ...]
    fibre_length: float
    tendon_slack_length: float
    pennation: float
    pcsa: float
    mass: float
    cylinder: str


@dataclass(frozen=True)
class MusclePart:
    """A muscle part of Table 1: name, element count, line type (S, VP, WS), mass (kg), volume (m^3)."""

    part: str
    name: str
    n_elements: int
    line_type: str
    mass: float
    volume: float


@dataclass(frozen=True)
class Cylinder:
    """A wrapping cylinder (Table A5): centre (m) and unit axis in ``segment``'s frame, radius (m)."""

    name: str
    segment: str
    centre: np.ndarray
    axis: np.ndarray
    radius: float
    # direction (segment frame) on which the muscles pass it in the neutral posture, for cylinders added by
    # a path refinement (tlem.model.path_refinements); Table A5's are in tlem.model.muscle_set.ANATOMICAL_SIDE
    side: np.ndarray | None = None


@dataclass(frozen=True)
class Sphere:
    """A wrapping sphere added by a path refinement (tlem.model.path_refinements): centre (m) in ``segment``'s
    frame, radius (m)."""

    name: str
    segment: str
    centre: np.ndarray
    radius: float


@dataclass(frozen=True)
class Joint:
    """A joint of Table A6: its centre in each adjacent segment (m) and its unit axis (or None)."""

    name: str
    centre: dict[str, np.ndarray]
    axis: np.ndarray | None


@dataclass(frozen=True)
class Ligament:
    """A ligament element (Table A4), a length-only path."""

    name: str
    points: tuple[PathPoint, ...]


@dataclass(frozen=True)
class Dataset:
    """The TLEM 2.0 dataset as tlem uses it (right side; SI units)."""

    segments: tuple[str, ...]
    joints: dict[str, Joint]
    landmarks: dict[str, dict[str, np.ndarray]]  # segment -> landmark name -> position (m)
    parts: tuple[MusclePart, ...]
    elements: tuple[MuscleElement, ...]
    cylinders: dict[str, Cylinder]
    ligaments: tuple[Ligament, ...]
    lumbar_joint_centre: np.ndarray  # in the pelvis (mid-ASIS) frame, m
    patellar_ligament: dict[str, np.ndarray]  # attachment on "patella" and "tibia" (m)
    meshes: dict[str, Path]  # segment -> right-side mesh file (OBJ, m, segment frame)
    notes: tuple[str, ...] = field(default=())
    source: str = ""
    # Per right-side segment (x, y, z) factors applied to its geometry by tlem.model.scaling (the
    # generic dataset has none: all ones). Used to scale the bone meshes (tlem.model.meshes).
    segment_scale: dict[str, np.ndarray] = field(default_factory=dict)
    spheres: dict[str, Sphere] = field(default_factory=dict)  # wrapping spheres of path refinements

    def surface(self, name: str) -> "Cylinder | Sphere":
        """The wrapping cylinder or sphere called ``name``."""
        return self.cylinders[name] if name in self.cylinders else self.spheres[name]

    def scale_of(self, segment: str) -> np.ndarray:
        """(3,) scale factors of a right-side segment (``femur``, ``pelvis``...); ones if unscaled."""
        return np.asarray(self.segment_scale.get(segment, np.ones(3)), float).copy()

    def element(self, name: str) -> MuscleElement:
        for element in self.elements:
            if element.name == name:
                return element
        raise KeyError(name)


def _read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        lines = [line for line in handle if not line.startswith("#")]
    return list(csv.DictReader(lines))


def _xyz(row: dict[str, str], prefix: str = "") -> np.ndarray:
    return np.array([float(row[f"{prefix}x_m"]), float(row[f"{prefix}y_m"]), float(row[f"{prefix}z_m"])])


@lru_cache(maxsize=4)
def load_dataset(directory: str | Path | None = None, refined: bool = True) -> Dataset:
    """Read the converted dataset (default: the copy inside the installed package), with the path
    refinements of :mod:`tlem.model.path_refinements` applied (``refined=False``: TLEM 2.0's paths as
    published)."""
    directory = Path(directory) if directory is not None else DATA_DIR
    summary = json.loads((directory / "segments.json").read_text())

    joints = {
        name: Joint(name, {seg: np.array(c) for seg, c in j["centre"].items()},
                    None if j["axis"] is None else np.array(j["axis"]))
        for name, j in summary["joints"].items()
    }
    landmarks: dict[str, dict[str, np.ndarray]] = {}
    for row in _read_csv(directory / "landmarks.csv"):
        landmarks.setdefault(row["segment"], {})[row["landmark"]] = _xyz(row)

    parts = tuple(
        MusclePart(r["part"], r["name"], int(r["n_elements"]), r["line_type"], float(r["mass_kg"]), float(r["volume_m3"]))
        for r in _read_csv(directory / "muscle_parts.csv")
    )
    points: dict[str, list[PathPoint]] = {}
    for r in _read_csv(directory / "muscle_points.csv"):
        points.setdefault(r["element"], []).append(PathPoint(r["type"], r["segment"], _xyz(r)))
    elements = tuple(
        MuscleElement(
            name=r["element"], part=r["part"], index=int(r["index"]), points=tuple(points[r["element"]]),
            fibre_length=float(r["fibre_length_m"]), tendon_slack_length=float(r["tendon_slack_length_m"]),
            pennation=float(r["pennation_rad"]), pcsa=float(r["pcsa_m2"]), mass=float(r["mass_kg"]),
            cylinder=r["cylinder"],
        )
        for r in _read_csv(directory / "muscle_elements.csv")
    )
    cylinders = {
        r["cylinder"]: Cylinder(r["cylinder"], r["segment"], _xyz(r),
                                np.array([float(r["axis_x"]), float(r["axis_y"]), float(r["axis_z"])]), float(r["radius_m"]))
        for r in _read_csv(directory / "cylinders.csv")
    }
    lig_points: dict[str, list[PathPoint]] = {}
    for r in _read_csv(directory / "ligament_points.csv"):
        lig_points.setdefault(r["ligament"], []).append(PathPoint(r["type"], r["segment"], _xyz(r)))
    ligaments = tuple(Ligament(name, tuple(p)) for name, p in lig_points.items())

    meshes = {name: directory / info["file"] for name, info in summary["meshes"].items()}
    dataset = Dataset(
        segments=tuple(summary["segments"]), joints=joints, landmarks=landmarks, parts=parts, elements=elements,
        cylinders=cylinders, ligaments=ligaments,
        lumbar_joint_centre=np.array(summary["lumbar_joint_centre_in_pelvis"]),
        patellar_ligament={k: np.array(v) for k, v in summary["patellar_ligament"].items()},
        meshes=meshes, notes=tuple(summary["notes"]), source=summary["source"],
    )
    if not refined:
        return dataset
    # imported here: the refinements module builds on this module's types
    from tlem.model.path_refinements import refine

    return refine(dataset)
