"""Every setting of a gait run, with its default (all written to ``summary.json``): :class:`RunSettings` (how the
run computes) and :class:`GaitSettings` (what one gait run is given besides its trial: the subject, the files beside
the trial, the time range, and its RunSettings), the one settings object of :func:`tlem.pipeline.gait.run_gait`."""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from muscles.criteria import CRITERIA
from muscles.hill import PE_SH, PE_XM
from tlem.errors import TlemError

if TYPE_CHECKING:  # the command line builds its parsers from this module at start: no reader imported for a type
    from tlem.io.trial import Trial

IK_FLAG_MM = 20.0  # `tlem ik`'s report flags frames whose RMS marker residual exceeds this (mm)
# the load-sharing bounds (SharingSettings.bounds; a test checks that they agree), written out so that the command
# line's parsers do not import the solver; the criteria are muscles.criteria's registry (numpy only)
BOUNDS = ("ifdo", "ido")
TENDON_SLACK_LENGTHS = ("calibrated", "table")
TENDONS = ("rigid", "compliant")  # muscles.sharing.TENDONS (a test checks that they agree)
STRENGTHS = ("specimen", "handsfield")  # tlem.model.strength.STRENGTHS (a test checks that they agree)
PASSIVE_STRAINS = ("mtu", "fibre")  # muscles.hill.passive_force's strain readings
# PEsh and PExm accepted: both > 0 (eq. 7 divides by them); beyond PEsh 20 the curve is a step at PExm, and a
# PExm of 5 (500 % strain at F_max) is no longer a passive element: a margin around any published value.
PASSIVE_SHAPE_RANGE = (0.0, 20.0)
PASSIVE_STRAIN_RANGE = (0.0, 5.0)  # tlem.model.muscle_set.TlemMuscles.hill_parameters
# Specific tension accepted, N/cm². Reported human values span 2-73 N/cm² in vivo (Persad et al. 2024,
# J Appl Physiol 137:945-962, a systematic review of 96 values from 30 studies) and 35-137 N/cm² in the
# older primary sources listed by Buchanan 1995 (Med Eng Phys 17:529-536); the range holds all of them
# with a margin, and is the one a scenario file's specific_tension accepts (tlem.analyses.scenario_file).
SIGMA_RANGE_N_CM2 = (1.0, 200.0)
# A tendon lengthening beyond +-20 cm is longer than any tendon of the model (the scenario file's bound).
TENDON_CHANGE_RANGE_M = (-0.2, 0.2)
# IK joint-range margin: beyond 90 deg every joint's range is wider than any joint can move.
IK_MARGIN_RANGE_DEG = (0.0, 90.0)
CAPSULE_LIGAMENTS = ("iliofemoral", "ischiofemoral", "pubofemoral")  # tlem.model.ligament_set.SCHLEIFENBAUM_2016
CAPSULE_STRAIN_RANGE = (-0.5, 0.5)  # strain of a capsule line in the neutral posture
# IFDO's activation dynamics (thesis ch. 5 eq. 1-3): excitation, activation and deactivation time constants, s.
# muscles.activation_dynamics.ActivationDynamics's defaults (a test checks that they agree), written out so that
# the command line does not import the muscle layer; their sources and a sensitivity table on the demo trial:
# docs/validation/activation_dynamics.md. Accepted: above 0 (eq. 3 divides by them) up to 1 s, ten times any
# published value.
ACTIVATION_TIME_CONSTANTS_S = (0.040, 0.010, 0.040)
ACTIVATION_TIME_RANGE_S = (0.0, 1.0)
# The reserve actuators' cost per N·m in the criterion's normalised units (muscles.sharing.SharingSettings's
# reserve_linear, the same default): an exact L1 penalty, so a reserve is used only where the muscles cannot
# balance the frame; scripts/reserve_weight.py shows the effect of other weights on the demo trial.
RESERVE_WEIGHT_DEFAULT = 1e4
# IFDO's decision interval, s (muscles.sharing.SharingSettings.ifdo_step, the same default): the thesis's gait data
# were sampled at 50 Hz (ch. 5.2.3); frames closer than that are solved from the last advanced activation state,
# so that the results do not depend on the capture rate (docs/validation/activation_dynamics.md). None: every
# frame advances the state.
IFDO_STEP_S = 0.02
# The tendon settings of the gait run before issue 17's calibration (TLEM 2.0's Table A7 tendon slack lengths, the
# thesis's +5 cm patellar and +2 cm Achilles lengthening): the "before" of the validation pages' comparisons.
BEFORE_TENDON_CALIBRATION = {"tendon_slack_lengths": "table", "tendon_lengthening_m": (0.05, 0.02)}
BALANCED_DEFAULT = tuple(
    f"{c}_{s}" for s in "rl" for c in ("hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "ankle_angle")
)


@dataclass
class RunSettings:
    """Every setting of a gait run, with its default (all written to summary.json)."""

    criterion: str = "energy"
    bounds: str = "ifdo"
    sigma_n_cm2: float = 45.0  # thesis ch. 5.2.4
    balanced: tuple[str, ...] = BALANCED_DEFAULT  # thesis ch. 5.2.5
    coordinate_cutoff_hz: float = 6.0
    marker_cutoff_hz: float = 6.0
    force_cutoff_hz: float = 6.0
    reserve_report_nm: float = 1.0
    # F_pe <= 1 x F_max: Winters & Stark's exponential reaches F_max at its strain PExm and is not
    # defined beyond; short distal vastus elements exceed it at swing-phase knee flexion.
    passive_cap: float | None = 1.0
    # The passive element (thesis ch. 4 eq. 7, muscles.hill.passive_force): the strain it reads ("mtu": the
    # musculotendon length's, the thesis's reading; "fibre": the fibre's, Winters & Stark's), PEsh and PExm
    # (Winters & Stark 1988 as cited by the thesis). Compared with measured passive moments (Riener & Edrich
    # 1999) in docs/validation/passive_moments.md, which gives the reason for these defaults.
    passive_strain: str = "mtu"
    passive_pe_sh: float = PE_SH
    passive_pe_xm: float = PE_XM
    use_force_velocity: bool = True
    # Boone & Azen's active ranges (the model's limits) are exceeded in weight-bearing gait (ankle
    # dorsiflexion beyond 12.6 deg, hip extension beyond 12.1 deg in late stance): inverse
    # kinematics gets this margin on every joint range so that it does not clamp the walk.
    ik_limit_margin_deg: float = 15.0
    # marker name -> IK weight in place of the marker set's (0: leave the marker out); empty: the set's
    ik_marker_weights: dict = field(default_factory=dict)
    # tendon slack lengths: "calibrated" to each element's path in a posture where its fibre is optimal
    # (tlem.model.tendon_calibration: AnyBody's TLEM calibration postures), or TLEM 2.0's Table A7 values
    # ("table"), which do not fit TLEM 2.0's own paths (docs/validation/tendon_calibration.md)
    tendon_slack_lengths: str = "calibrated"
    # (patellar, achilles) extra tendon lengthening, m, on top of the slack lengths. Thesis ch. 4.3-4.4
    # lengthens both by 5 cm for its uncalibrated TLEM 1.0 so that the strength curves peak where in vivo
    # ones do; the calibration puts the vasti's optimum at 50 deg knee flexion and the triceps surae's in
    # dorsiflexion instead (knee-extension peak at 42 deg, plantar-flexion peak at 5 deg dorsiflexion on
    # subject01: docs/validation/strength.md), so no extra lengthening by default.
    tendon_lengthening_m: tuple[float, float] = (0.0, 0.0)
    # "rigid": the thesis's tendon (ch. 4 eq. 3, L_se = 0); "compliant": Thelen 2003's tendon (3.3 % strain at F_max,
    # Zajac 1989) on the elements with tendon slack length >= optimal fibre length, its stretch carried from the
    # last frame's force (muscles.sharing, "Tendons"; docs/decisions.md, docs/validation/fibre_operating_lengths.md)
    tendon: str = "rigid"
    # the muscles' PCSA: "specimen" (TLEM 2.0's 85-year-old specimen, scaled by mass over length ratio: thesis appendix,
    # tlem.model.scaling) or "handsfield" (the subject's muscle volumes from Handsfield et al. 2014's mass x height
    # regressions / TLEM's optimal fibre lengths, tlem.model.strength; docs/decisions.md "Subject strength")
    strength: str = "specimen"
    equilibrium_check_tolerance_nm: float = 1e-6
    # (tau_e, tau_act, tau_deact), s: see ACTIVATION_TIME_CONSTANTS_S
    activation_time_constants_s: tuple[float, float, float] = ACTIVATION_TIME_CONSTANTS_S
    reserve_weight: float = RESERVE_WEIGHT_DEFAULT  # see RESERVE_WEIGHT_DEFAULT
    ifdo_step_s: float | None = IFDO_STEP_S  # see IFDO_STEP_S
    # the hip capsule ligaments (tlem.model.ligament_set) carry part of the hip moments and load the joints
    hip_ligaments: bool = True
    # strain of the capsule lines in the model's neutral posture (0: slack there, tlem.model.ligament_set): one
    # value, or per ligament {"iliofemoral": .., "ischiofemoral": .., "pubofemoral": ..} (others 0); a what-if
    # against docs/validation/hip_capsule.md (van Arkel et al. 2015), not a calibrated value
    hip_capsule_strain: float | dict = 0.0

    def __post_init__(self):
        """Every value checked here, so that the API and the command line refuse the same things at once."""
        if self.criterion not in CRITERIA:
            raise TlemError(f"settings: criterion must be one of {', '.join(CRITERIA)}, got {self.criterion!r}")
        if self.bounds not in BOUNDS:
            raise TlemError(f"settings: bounds must be one of {', '.join(BOUNDS)}, got {self.bounds!r}")
        self.sigma_n_cm2 = _number(
            "sigma_n_cm2 (--sigma, specific tension in N/cm²)", self.sigma_n_cm2, *SIGMA_RANGE_N_CM2
        )
        for name in ("coordinate_cutoff_hz", "marker_cutoff_hz", "force_cutoff_hz"):
            if getattr(self, name) is not None:  # None: not filtered
                setattr(self, name, _number(f"{name} (Hz)", getattr(self, name), 0.0, math.inf, open_low=True))
        self.reserve_report_nm = _number("reserve_report_nm", self.reserve_report_nm, 0.0, math.inf)
        if self.passive_cap is not None:
            self.passive_cap = _number(
                "passive_cap (multiple of F_max)", self.passive_cap, 0.0, math.inf, open_low=True
            )
        if self.passive_strain not in PASSIVE_STRAINS:
            raise TlemError(
                f"settings: passive_strain must be one of {', '.join(PASSIVE_STRAINS)}, got {self.passive_strain!r}"
            )
        self.passive_pe_sh = _number(
            "passive_pe_sh (PEsh, passive-element shape)", self.passive_pe_sh, *PASSIVE_SHAPE_RANGE, open_low=True
        )
        self.passive_pe_xm = _number(
            "passive_pe_xm (PExm, strain at which F_pe = F_max)",
            self.passive_pe_xm,
            *PASSIVE_STRAIN_RANGE,
            open_low=True,
        )
        if not isinstance(self.use_force_velocity, bool):
            raise TlemError(f"settings: use_force_velocity must be true or false, got {self.use_force_velocity!r}")
        if self.tendon_slack_lengths not in TENDON_SLACK_LENGTHS:
            raise TlemError(
                f"settings: tendon_slack_lengths must be one of {', '.join(TENDON_SLACK_LENGTHS)}, "
                f"got {self.tendon_slack_lengths!r}"
            )
        if self.tendon not in TENDONS:
            raise TlemError(f"settings: tendon must be one of {', '.join(TENDONS)}, got {self.tendon!r}")
        if self.strength not in STRENGTHS:
            raise TlemError(f"settings: strength must be one of {', '.join(STRENGTHS)}, got {self.strength!r}")
        if not isinstance(self.hip_ligaments, bool):
            raise TlemError(f"settings: hip_ligaments must be true or false, got {self.hip_ligaments!r}")
        strain = self.hip_capsule_strain
        if isinstance(strain, dict):
            unknown = set(strain) - set(CAPSULE_LIGAMENTS)
            if unknown:
                raise TlemError(
                    f"settings: hip_capsule_strain names no capsule ligament {sorted(unknown)} "
                    f"(the capsule has {', '.join(CAPSULE_LIGAMENTS)})"
                )
            self.hip_capsule_strain = {
                k: _number(f"hip_capsule_strain[{k!r}]", v, *CAPSULE_STRAIN_RANGE) for k, v in strain.items()
            }
        else:
            self.hip_capsule_strain = _number("hip_capsule_strain", strain, *CAPSULE_STRAIN_RANGE)
        self.ik_limit_margin_deg = _number("ik_limit_margin_deg", self.ik_limit_margin_deg, *IK_MARGIN_RANGE_DEG)
        if not isinstance(self.ik_marker_weights, dict) or not all(isinstance(k, str) for k in self.ik_marker_weights):
            raise TlemError(
                f"settings: ik_marker_weights must map marker names to weights, got {self.ik_marker_weights!r}"
            )
        self.ik_marker_weights = {
            k: _number(f"ik_marker_weights[{k!r}]", v, 0.0, math.inf) for k, v in self.ik_marker_weights.items()
        }
        t = self.tendon_lengthening_m
        if isinstance(t, (str, bytes)) or not hasattr(t, "__len__") or len(t) != 2:
            raise TlemError(f"settings: tendon_lengthening_m must be (patellar, achilles) in m, got {t!r}")
        self.tendon_lengthening_m = tuple(
            _number(f"tendon_lengthening_m[{i}] (m)", x, *TENDON_CHANGE_RANGE_M) for i, x in enumerate(t)
        )
        self.equilibrium_check_tolerance_nm = _number(
            "equilibrium_check_tolerance_nm", self.equilibrium_check_tolerance_nm, 0.0, math.inf, open_low=True
        )
        a = self.activation_time_constants_s
        if isinstance(a, (str, bytes)) or not hasattr(a, "__len__") or len(a) != 3:
            raise TlemError(
                f"settings: activation_time_constants_s must be (tau_e, tau_act, tau_deact) in s, got {a!r}"
            )
        checked = []
        for i, (name, x) in enumerate(zip(("tau_e", "tau_act", "tau_deact"), a, strict=False)):
            value = x if isinstance(x, numbers.Real) and not isinstance(x, bool) else None
            if value is None or not (math.isfinite(value) and 0.0 < value <= ACTIVATION_TIME_RANGE_S[1]):
                ms = f" ({1000 * value:g} ms)" if value is not None and math.isfinite(value) else ""
                raise TlemError(
                    f"settings: activation_time_constants_s[{i}] ({name}; --activation-time-constants in "
                    f"ms) must be a time in (0, {1000 * ACTIVATION_TIME_RANGE_S[1]:g}] ms, got {x!r} s{ms}"
                )
            checked.append(float(value))
        self.activation_time_constants_s = tuple(checked)
        if self.ifdo_step_s is not None:
            self.ifdo_step_s = _number(
                "ifdo_step_s (IFDO's decision interval, s)", self.ifdo_step_s, 0.0, 1.0, open_low=True
            )
        self.reserve_weight = _number(
            "reserve_weight (cost per N·m of a reserve)", self.reserve_weight, 0.0, math.inf, open_low=True
        )
        b = self.balanced
        if isinstance(b, str) or not hasattr(b, "__iter__"):
            raise TlemError(f"settings: balanced must be a list of coordinate names, got {b!r}")
        b = tuple(b)
        unknown = [] if b == BALANCED_DEFAULT else [c for c in b if c not in _joint_coordinates()]
        if not b or unknown or len(set(b)) != len(b):
            raise TlemError(
                f"settings: balanced must be distinct joint coordinates (known: "
                f"{', '.join(_joint_coordinates())}); got {', '.join(map(str, unknown or b)) or 'none'}"
            )
        self.balanced = b

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}

    @property
    def coordinate_filter_period_s(self) -> float:
        """s: one period of the coordinate filter's cut-off (0 unfiltered), how far the zero-lag filter's edges reach
        into the kinematics (and so the accelerations and moments): at the recording's ends, around a marker lost."""
        return 1.0 / self.coordinate_cutoff_hz if self.coordinate_cutoff_hz else 0.0


@dataclass(frozen=True)
class GaitSettings:
    """What one gait run is given besides its trial (:func:`tlem.pipeline.gait.run_gait`); every field optional.

    static: the static trial for scaling (a file, or a :class:`tlem.io.trial.Trial` in the lab frame); default: the
        model scaled from the walking trial's first frames.
    mass: body mass, kg; default: the trial's subject data, else weighed by the static trial's plates.
    height: stature, m (the inertia regression); default: the trial's, else estimated from the leg lengths.
    markerset: marker-set name or TOML file; default: the best-matching shipped set.
    static_time: (start, end) s of the static frames; default: chosen (:func:`tlem.stages.calibration.static_frames`).
    coordinates: a ``.mot`` of coordinates to use instead of inverse kinematics.
    coordinates_model: the OpenSim model whose conventions ``coordinates`` has; default: recognised from the file.
    grf: the ground reactions of a ``.trc`` trial (default: the ``_grf.mot`` beside it), or ``"predict"``: predicted
        from the motion (contact actuators in the load sharing; the trial's plates, if any, only compared).
    ik_setup: an OpenSim IK set-up file (marker weights, coordinate tasks, time range).
    emg: EMG channel -> model muscle (``{"RVAS": "vastus_lateralis_r"}``) beside the shipped label table.
    time_range: (start, end) s to analyse; default: the frames with markers and kinematics.
    progress: a progress bar per stage (rich).
    run: how the run computes (:class:`RunSettings`: filters, IK, load sharing, model options).
    """

    static: str | os.PathLike | Trial | None = None
    mass: float | None = None
    height: float | None = None
    markerset: str | os.PathLike | None = None
    static_time: tuple[float, float] | None = None
    coordinates: str | os.PathLike | None = None
    coordinates_model: str | None = None
    grf: str | os.PathLike | None = None
    ik_setup: str | os.PathLike | None = None
    emg: dict[str, str] | None = None
    time_range: tuple[float, float] | None = None
    progress: bool = True
    run: RunSettings = field(default_factory=lambda: RunSettings())

    def __post_init__(self):
        if self.coordinates_model is not None and self.coordinates is None:  # it would be ignored
            raise TlemError(
                "run_gait: coordinates_model names the model of a coordinates file: give coordinates too, or neither"
            )

    @classmethod
    def of(cls, settings: GaitSettings | RunSettings | None = None, **fields) -> GaitSettings:
        """A GaitSettings from ``settings`` (a GaitSettings, or a RunSettings for its ``run``) with ``fields``
        (GaitSettings field names: the keyword call ``run_gait(trial, mass=..., settings=RunSettings())``) set;
        a TlemError naming an unknown one."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(fields) - names)
        if unknown:
            raise TlemError(f"run_gait: unknown argument(s) {', '.join(unknown)} (known: {', '.join(sorted(names))})")
        if isinstance(settings, RunSettings):
            return cls(**fields, run=settings)
        if settings is None:
            return cls(**fields)
        if not isinstance(settings, GaitSettings):
            raise TlemError(
                f"run_gait: settings must be a tlem.pipeline.settings.GaitSettings or RunSettings, got "
                f"{settings!r} (e.g. GaitSettings(mass=72.6, run=RunSettings(criterion='energy')))"
            )
        return dataclasses.replace(settings, **fields) if fields else settings


def _joint_coordinates() -> tuple[str, ...]:
    """The model's joint coordinates (those after the pelvis's six)."""
    # imported here: the command line builds its parsers from RunSettings() at start, which should not load
    # pinocchio (`tlem --help`); only settings with other balanced coordinates than the default need it
    from tlem.model.skeleton import COORDINATE_NAMES

    return COORDINATE_NAMES[6:]


def _number(name: str, value, lo: float, hi: float, *, open_low: bool = False) -> float:
    """``value`` as a float in [lo, hi] ((lo, hi] with ``open_low``), or a TlemError naming the setting."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise TlemError(f"settings: {name} must be a finite number, got {value!r}")
    number = float(value)
    if number < lo or number > hi or (open_low and number == lo):
        low = f"({lo:g}" if open_low else f"[{lo:g}"
        raise TlemError(f"settings: {name} must be in {low}, {hi:g}], got {value!r}")
    return number
