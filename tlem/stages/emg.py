"""Surface EMG beside the model's neural input (thesis ch. 5, Fig. 3 and 5).

What is **measured**: the EMG channels of the trial (``trial.analogs``), processed as the thesis
processes them (ch. 5.2, and again ch. 6.2): a 3rd-order Butterworth high-pass at 20 Hz, full-wave
rectification, a 2nd-order Butterworth low-pass at 25 Hz, both filters zero-lag (applied forward and
backward, :func:`scipy.signal.filtfilt`). The envelope is normalised to its maximum over the analysed
frames (the thesis scales the neural input to the EMG's maximum; dividing both by their maxima is the
same comparison).

What is **modelled**: the neural input (IFDO's excitation, or the activation without IFDO) of the
muscle's elements, PCSA-weighted mean over the elements of the muscle on that side (a surface
electrode sees the muscle, not one of TLEM's elements), normalised to its maximum as well.

Channels map to muscles three ways, the first that applies:

1. the user's mapping ``CHANNEL=MUSCLE`` (``MUSCLE`` a TLEM group, part or element with its side,
   ``gastrocnemius_r``, ``gastrocnemius_medialis_l``);
2. the documented label table :data:`LABELS` for common lab labels (``RGAS``, ``R GMED``, ``L_TA``);
   a side prefix (R/L, Right/Left) gives the side;
3. otherwise the channel is not EMG for tlem (force plate channels, unknown labels) and is skipped.

Agreement (per channel, over the analysed frames or one gait cycle): Pearson correlation of the
normalised curves, and on/off: a signal is "on" where it exceeds :data:`ON_THRESHOLD` of its own
maximum. The threshold is a display choice of tlem, not a value from the thesis (which compares the
curves by eye); it is written with every result.

This module computes and returns data; :mod:`tlem.pipeline.emg` runs it in a gait run and
:mod:`tlem.output.emg` writes ``emg.sto`` and draws ``emg.png``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import butter, filtfilt

from tlem.errors import TlemError

# thesis ch. 5.2 (and ch. 6.2): high pass 3rd order 20 Hz, rectify, low pass 2nd order 25 Hz, zero lag
HIGHPASS_HZ, HIGHPASS_ORDER = 20.0, 3
LOWPASS_HZ, LOWPASS_ORDER = 25.0, 2
#: fraction of a curve's own maximum above which it counts as "on" (a tlem choice; see the module docstring)
ON_THRESHOLD = 0.3

#: common EMG labels (without side) -> TLEM muscle (group or part) and what tlem assumed about the label.
LABELS: dict[str, tuple[str, str]] = {
    "GMAX": ("gluteus_maximus", "gluteus maximus"),
    "GMED": ("gluteus_medius", "gluteus medius"),
    "GLUTMED": ("gluteus_medius", "gluteus medius"),
    "GLUTMAX": ("gluteus_maximus", "gluteus maximus"),
    "TFL": ("tensor_fasciae_latae", "tensor fasciae latae"),
    "ADD": ("adductor_longus", "adductors (adductor longus assumed)"),
    "RF": ("rectus_femoris", "rectus femoris"),
    "RECT": ("rectus_femoris", "rectus femoris"),
    "RECFEM": ("rectus_femoris", "rectus femoris"),
    "VL": ("vastus_lateralis", "vastus lateralis"),
    "VASLAT": ("vastus_lateralis", "vastus lateralis"),
    "VAS": ("vastus_lateralis", "vastus, assumed the lateralis (the SENIAM site the thesis measured, ch. 5.2)"),
    "VM": ("vastus_medialis", "vastus medialis"),
    "VASMED": ("vastus_medialis", "vastus medialis"),
    "BF": ("biceps_femoris", "biceps femoris"),
    "BICFEM": ("biceps_femoris", "biceps femoris"),
    "LATHAM": ("biceps_femoris", "lateral hamstring (biceps femoris)"),
    "LHAM": ("biceps_femoris", "lateral hamstring (biceps femoris)"),
    "LAT": (
        "biceps_femoris",
        "assumed the lateral hamstring (biceps femoris): beside VAS, GAS and TIB it "
        "completes the thesis's four muscles (ch. 5.2); not stated in the file",
    ),
    "ST": ("semitendinosus", "semitendinosus"),
    "SEMIT": ("semitendinosus", "semitendinosus"),
    "SM": ("semimembranosus", "semimembranosus"),
    "MEDHAM": ("semitendinosus", "medial hamstrings (semitendinosus assumed)"),
    "MHAM": ("semitendinosus", "medial hamstrings (semitendinosus assumed)"),
    "GAS": ("gastrocnemius", "gastrocnemius (both heads)"),
    "GASTROC": ("gastrocnemius", "gastrocnemius (both heads)"),
    "MG": ("gastrocnemius_medialis", "gastrocnemius medialis"),
    "GM": ("gastrocnemius_medialis", "gastrocnemius medialis"),
    "MGAS": ("gastrocnemius_medialis", "gastrocnemius medialis"),
    "LG": ("gastrocnemius_lateralis", "gastrocnemius lateralis"),
    "LGAS": ("gastrocnemius_lateralis", "gastrocnemius lateralis"),
    "SOL": ("soleus", "soleus"),
    "TA": ("tibialis_anterior", "tibialis anterior"),
    "TIB": ("tibialis_anterior", "tibialis anterior"),
    "TIBANT": ("tibialis_anterior", "tibialis anterior"),
    "PL": ("peroneus_longus", "peroneus longus"),
    "PER": ("peroneus_longus", "peroneus (longus assumed)"),
    "PERL": ("peroneus_longus", "peroneus longus"),
}
# Labels that start with the side letter and would read as another label with a side: "LGAS" is the left
# gastrocnemius in the IST file (the L of LGAS is its side, as the R of RGAS), so a side prefix is taken first.


@dataclass(frozen=True)
class EmgChannel:
    """One EMG channel mapped to one model muscle."""

    channel: str
    muscle: str  # group, part or element name with side suffix, e.g. ``gastrocnemius_r``
    source: str  # "user" or "label table"
    meaning: str  # what tlem took the label to mean


@dataclass
class EmgComparison:
    """EMG envelopes (measured) and the model's neural input (modelled) on the model's time base."""

    time: np.ndarray  # (n,) s, the model frames
    channels: list[EmgChannel]
    envelope: np.ndarray  # (n, k) measured, normalised to 1 at each channel's maximum over the frames
    envelope_raw_max: np.ndarray  # (k,) the envelope maxima in the channel's units (V)
    neural_input: np.ndarray  # (n, k) modelled, normalised to 1 at its maximum
    activation: np.ndarray  # (n, k) modelled, normalised to the neural input's maximum
    settings: dict = field(default_factory=dict)
    agreement: list[dict] = field(default_factory=list)  # per channel, filled by :func:`agreement`


def settings_dict() -> dict:
    return {
        "highpass": {"cutoff_hz": HIGHPASS_HZ, "order": HIGHPASS_ORDER, "type": "Butterworth"},
        "rectification": "full wave",
        "lowpass": {"cutoff_hz": LOWPASS_HZ, "order": LOWPASS_ORDER, "type": "Butterworth"},
        "zero_lag": "filtfilt (forward and backward)",
        "source": "thesis ch. 5.2",
        "normalisation": "each curve to its maximum over the analysed frames (thesis Fig. 3: neural input "
        "scaled to the EMG's maximum)",
        "model_curve": "PCSA-weighted mean over the muscle's elements",
        "on_threshold": ON_THRESHOLD,
    }


def envelope(signal: np.ndarray, rate: float) -> np.ndarray:
    """The thesis's linear envelope of raw EMG ``signal`` (n,) or (n, k) sampled at ``rate`` Hz (module docstring).

    The mean is removed first (a DC offset passes no high-pass anyway; it keeps the filter's start clean).
    """
    x = np.asarray(signal, float)
    if rate <= 2 * max(HIGHPASS_HZ, LOWPASS_HZ):
        raise TlemError(
            f"EMG sampled at {rate:g} Hz: the thesis's filters (20 Hz high-pass, 25 Hz low-pass) "
            f"need more than {2 * max(HIGHPASS_HZ, LOWPASS_HZ):g} Hz"
        )
    if not np.all(np.isfinite(x)):
        raise TlemError("EMG channel has missing samples (NaN): it cannot be filtered")
    nyquist = rate / 2
    b, a = butter(HIGHPASS_ORDER, HIGHPASS_HZ / nyquist, btype="highpass")
    high = filtfilt(b, a, x - x.mean(axis=0), axis=0)
    b, a = butter(LOWPASS_ORDER, LOWPASS_HZ / nyquist, btype="lowpass")
    return filtfilt(b, a, np.abs(high), axis=0)


_SIDE = re.compile(r"^(right|left|r|l)[\s_\-.]*", re.IGNORECASE)


def label_muscle(label: str) -> tuple[str, str, str] | None:
    """(TLEM muscle, side "r"/"l", meaning) of a common EMG label (``RGAS``, ``R GMED``, ``Left_TA``), or None."""
    text = label.strip()
    match = _SIDE.match(text)
    if match is None:
        return None
    side = match.group(1)[0].lower()
    key = re.sub(r"[\s_\-.]", "", text[match.end() :]).upper()
    if key.startswith("EMG"):
        key = key[3:]
    if key not in LABELS:
        return None
    muscle, meaning = LABELS[key]
    return f"{muscle}_{side}", side, meaning


def parse_mapping(items) -> dict[str, str]:
    """``["RGAS=gastrocnemius_r", ...]`` (``tlem run --emg``), or a dict such as a TOML file's ``[emg]``
    table (``RGAS = "gastrocnemius_r"``) -> {channel: muscle}."""
    out = {}
    if isinstance(items, dict):
        items = list(items.items())
    for item in items or ():
        if isinstance(item, tuple):
            channel, muscle = item
            if not isinstance(muscle, str):
                raise TlemError(
                    f'EMG mapping {channel}: the muscle must be a name such as "gastrocnemius_r", got {muscle!r}'
                )
        else:
            channel, sep, muscle = str(item).partition("=")
            if not sep:
                raise TlemError(f"--emg expects CHANNEL=MUSCLE (e.g. RGAS=gastrocnemius_r), got {item!r}")
        channel, muscle = str(channel).strip(), str(muscle).strip()
        if not channel or not muscle:
            raise TlemError(f"--emg expects CHANNEL=MUSCLE (e.g. RGAS=gastrocnemius_r), got {item!r}")
        if out.get(channel, muscle) != muscle:  # one channel records one muscle: the last must not win unseen
            raise TlemError(f"EMG channel {channel} is mapped twice, to {out[channel]} and to {muscle}: give it once")
        out[channel] = muscle
    return out


def map_channels(channel_names, user: dict[str, str] | None, select) -> list[EmgChannel]:
    """The EMG channels to compare: the user's mapping, then the label table (module docstring).

    ``select(muscle)`` returns the element indices of a muscle name (``TlemMuscles.select``); a user's
    channel not in the file, or a muscle that names no element, stops with one line.
    """
    names = list(channel_names)
    user = dict(user or {})
    out = []
    for channel, muscle in user.items():
        if channel not in names:
            labelled = [n for n in names if n.strip()]
            unnamed = len(names) - len(labelled)
            raise TlemError(
                f"EMG channel {channel!r} is not in the trial (analog channels: {', '.join(labelled)}"
                + (f", and {unnamed} without a label" if unnamed else "")
                + ")"
            )
        if muscle[-2:] not in ("_r", "_l"):
            raise TlemError(f"EMG mapping {channel}={muscle}: give the side, e.g. {muscle}_r")
        if len(select(muscle)) == 0:
            raise TlemError(
                f"EMG mapping {channel}={muscle}: no TLEM muscle, part or element of that name "
                "(groups such as gastrocnemius_r, parts such as gastrocnemius_medialis_r)"
            )
        out.append(EmgChannel(channel, muscle, "user", "given by the user"))
    for channel in names:
        if channel in user:
            continue
        found = label_muscle(channel)
        if found is None:
            continue
        muscle, _, meaning = found
        if len(select(muscle)):
            out.append(EmgChannel(channel, muscle, "label table", meaning))
    return out


def muscle_curve(values: np.ndarray, indices, pcsa: np.ndarray) -> np.ndarray:
    """PCSA-weighted mean over the elements ``indices`` of (n, elements) ``values``."""
    idx = np.asarray(indices, int)
    w = pcsa[idx] / pcsa[idx].sum()
    return values[:, idx] @ w


def compare(
    analog,
    channels: list[EmgChannel],
    time: np.ndarray,
    neural_input: np.ndarray,
    activation: np.ndarray,
    select,
    pcsa: np.ndarray,
) -> EmgComparison:
    """Envelopes of ``channels`` of ``analog`` (a :class:`tlem.io.trial.Table`) on the model frames ``time``,
    beside the modelled neural input and activation (n, elements) of each channel's muscle."""
    k = len(channels)
    n = time.size
    env = np.zeros((n, k))
    raw_max = np.zeros(k)
    ni = np.zeros((n, k))
    act = np.zeros((n, k))
    inside = (analog.time >= time[0]) & (analog.time <= time[-1])
    if not inside.any():
        raise TlemError(
            f"the EMG channels ({analog.time[0]:.3f}–{analog.time[-1]:.3f} s) do not cover the analysed "
            f"frames ({time[0]:.3f}–{time[-1]:.3f} s)"
        )
    for j, ch in enumerate(channels):
        e = envelope(analog[ch.channel], analog.rate)
        e = np.interp(time, analog.time, e)
        raw_max[j] = e.max()
        env[:, j] = e / raw_max[j] if raw_max[j] > 0 else e
        idx = select(ch.muscle)
        model = muscle_curve(neural_input, idx, pcsa)
        peak = model.max()
        ni[:, j] = model / peak if peak > 0 else model
        a = muscle_curve(activation, idx, pcsa)
        act[:, j] = a / peak if peak > 0 else a
    return EmgComparison(time, channels, env, raw_max, ni, act, settings_dict())


def on_mask(curve: np.ndarray, threshold: float = ON_THRESHOLD) -> np.ndarray:
    """Where ``curve`` exceeds ``threshold`` of its maximum."""
    peak = np.max(curve) if curve.size else 0.0
    return curve > threshold * peak if peak > 0 else np.zeros(curve.shape, bool)


def _edges(mask: np.ndarray, pct: np.ndarray) -> tuple[float | None, float | None]:
    """% cycle of the first onset and last offset of ``mask``."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return None, None
    return float(pct[idx[0]]), float(pct[idx[-1]])


def agreement(emg: np.ndarray, model: np.ndarray, pct: np.ndarray, threshold: float = ON_THRESHOLD) -> dict:
    """Timing agreement of a measured and a modelled curve over one cycle (``pct``: % cycle of each frame):
    correlation, the fraction of the cycle where both are on or both off, onset and offset differences."""
    r = float(np.corrcoef(emg, model)[0, 1]) if np.std(emg) > 0 and np.std(model) > 0 else None
    e_on, m_on = on_mask(emg, threshold), on_mask(model, threshold)
    e0, e1 = _edges(e_on, pct)
    m0, m1 = _edges(m_on, pct)
    return {
        "correlation": r,
        "on_off_agreement": float(np.mean(e_on == m_on)),
        "emg_on_pct": float(100 * e_on.mean()),
        "model_on_pct": float(100 * m_on.mean()),
        "onset_difference_pct": None if e0 is None or m0 is None else m0 - e0,
        "offset_difference_pct": None if e1 is None or m1 is None else m1 - e1,
        "threshold": threshold,
    }
