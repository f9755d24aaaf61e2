"""Loading a model: the generic TLEM 2.0 one, or a subject's from a ``tlem scale`` folder.

A subject's folder holds ``model.json`` (written by :func:`tlem.output.calibration.save_scaled`):
mass, height, specimen mass, segment factors, hip centre and marker placement — enough to rebuild
the scaled dataset from the packaged TLEM 2.0 data, which :func:`read_scaled_model` does.
"""

from __future__ import annotations

import json
import math
import numbers
import os
from pathlib import Path

import numpy as np

from tlem.errors import TlemError
from tlem.model.build import TlemModel, build_model
from tlem.model.dataset import load_dataset
from tlem.model.markersets import MarkerPlacement
from tlem.model.scaling import scale_dataset
from tlem.model.skeleton import DEFAULT_HEIGHT_M, DEFAULT_MASS_KG

MODEL_FILE = "model.json"
FORMAT_VERSION = 1
# Body mass and stature accepted: the range the skeleton is built for (the same bounds as
# tlem.model.skeleton.build_skeleton and tlem.stages.calibration.scale_model check; the inertia regression
# of Dumas et al. 2007 is of adults). Checked here first so that the message names the file and the
# argument; grams or centimetres fall outside.
MASS_RANGE_KG = (20.0, 300.0)
HEIGHT_RANGE_M = (1.0, 2.5)


def check_body(mass, height, path=None) -> None:
    """A TlemError (naming ``path`` if given) unless ``mass`` (kg) and ``height`` (m) are numbers within
    :data:`MASS_RANGE_KG` and :data:`HEIGHT_RANGE_M` (None: not given, allowed)."""
    for name, value, (lo, hi), unit in (("mass", mass, MASS_RANGE_KG, "kg"), ("height", height, HEIGHT_RANGE_M, "m")):
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
            raise TlemError(f"{name} must be a number in {unit}, got {value!r}", path)
        if not lo <= value <= hi:
            raise TlemError(
                f"{name} {value:g} {unit} is outside {lo:g}-{hi:g} {unit}, the range of the model (a unit mistake?)",
                path,
            )


def read_scaled_model(path) -> TlemModel:
    """Rebuild a scaled model from a ``tlem scale`` folder (or its ``model.json``).

    The model's ``marker_placement`` holds the model markers (for ``tlem ik``); ``settings`` records
    ``scaling`` (factors, hip centre, marker set, specimen mass) and ``model_path``.
    """
    path = Path(path)
    file = path / MODEL_FILE if path.is_dir() else path
    if not file.exists():
        raise TlemError(f"not a scaled model: no {MODEL_FILE} (make one with `tlem scale`)", path)
    try:
        d = json.loads(file.read_text())
    except UnicodeDecodeError:
        raise TlemError(f"not a scaled model (a {MODEL_FILE} or a `tlem scale` folder): not text", file) from None
    except ValueError:  # not JSON: another kind of file (a trial given where a model goes?)
        raise TlemError(
            f"not a scaled model (a {MODEL_FILE} or a `tlem scale` folder): not JSON; make one with `tlem scale`", file
        ) from None
    except OSError as error:
        raise TlemError(f"cannot read the scaled model: {error.strerror or error}", file) from None
    if not isinstance(d, dict) or d.get("format") != "tlem scaled model":
        raise TlemError("not a tlem scaled model file", file)
    if d.get("version") != FORMAT_VERSION:
        raise TlemError(f"scaled model format version {d.get('version')}; this tlem reads {FORMAT_VERSION}", file)
    try:
        check_body(d["mass_kg"], d["height_m"], file)
        factors = {k: np.asarray(v, float) for k, v in d["factors"].items()}
        ds = scale_dataset(
            load_dataset(),
            factors,
            hip_centre=np.asarray(d["hip_centre_pelvis_m"], float),
            mass_ratio=float(d["mass_kg"]) / float(d["specimen_mass_kg"]),
        )
        settings = {
            "scaling": {k: d[k] for k in ("factors", "hip_centre_pelvis_m", "markerset", "specimen_mass_kg")},
            "model_path": str(file.parent),
        }
        placement = MarkerPlacement.from_dict(d["marker_placement"]) if d.get("marker_placement") else None
        return build_model(float(d["mass_kg"]), float(d["height_m"]), ds, marker_placement=placement, settings=settings)
    except KeyError as error:
        raise TlemError(f"the scaled model lacks {error}", file) from None
    except (TypeError, ValueError, AttributeError) as error:
        raise TlemError(f"the scaled model holds a value of the wrong kind: {error}", file) from None


def load_model(path=None, *, mass: float | None = None, height: float | None = None) -> TlemModel:
    """The TLEM model for a body mass (kg, default 75) and stature (m, default 1.75).

    With ``path`` (a folder written by ``tlem scale``, or its ``model.json``) the scaled subject
    model is rebuilt (:func:`read_scaled_model`); its mass and height are the recorded ones, and
    passing others is an error. Without a path the generic TLEM 2.0 geometry is used, with inertia
    from the regression for the given mass and height.
    """
    if path is not None and not isinstance(path, (str, os.PathLike)):
        raise TlemError(
            f"load_model: path must be a folder or file name, got {path!r} (mass and height are "
            f"keywords: load_model(mass=75, height=1.75))"
        )
    check_body(mass, height, path)
    if path is not None:
        model = read_scaled_model(path)
        for name, given, recorded in (("mass", mass, model.mass), ("height", height, model.height)):
            if given is not None and abs(float(given) - recorded) > 1e-9:
                raise TlemError(
                    f"the scaled model was made for {name} {recorded:g}; rescale with `tlem scale` "
                    f"instead of passing {name}={given:g}",
                    path,
                )
        return model
    return build_model(
        DEFAULT_MASS_KG if mass is None else float(mass), DEFAULT_HEIGHT_M if height is None else float(height)
    )
