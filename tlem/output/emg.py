"""``emg.sto`` and ``emg.png``: the trial's EMG (measured) beside the model's neural input (modelled).

Written when EMG channels map to model muscles (:mod:`tlem.stages.emg`); the agreement figures are in
``summary.json`` under ``emg``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from tlem.io.opensim import write_table
from tlem.io.trial import cycles_inside
from tlem.output.gait_plots import verdict_line
from tlem.output.plotting import pyplot


def write_emg(results, folder: Path, draw: bool = True) -> None:
    """``emg.sto`` and (``draw``) ``emg.png`` in ``folder`` (nothing when the run has no mapped EMG)."""
    comparison = results.emg
    if comparison is None:
        return
    folder = Path(folder)
    columns = {}
    for j, ch in enumerate(comparison.channels):
        columns[f"{ch.channel}_emg_envelope"] = comparison.envelope[:, j]
        columns[f"{ch.channel}_{ch.muscle}_model"] = comparison.neural_input[:, j]
    table = pd.DataFrame(columns, index=pd.Index(comparison.time, name="time"))
    s = results.summary
    settings = comparison.settings
    write_table(
        folder / "emg.sto",
        comparison.time,
        table,
        {
            "tlem_version": s["tlem_version"],
            "trial": s["inputs"]["trial"],
            "measured": "<channel>_emg_envelope: EMG high-pass 20 Hz 3rd order, rectified, low-pass 25 Hz 2nd "
            "order, zero lag (thesis ch. 5.2), normalised to 1 at its maximum over these frames",
            "modelled": f"<channel>_<muscle>_model: {settings.get('model_quantity', 'neural input')}, "
            "PCSA-weighted mean over the muscle's elements, normalised to 1 at its maximum",
            "mapping": "; ".join(f"{c.channel}={c.muscle} ({c.source}: {c.meaning})" for c in comparison.channels),
        },
    )
    if draw:
        plot_emg(results, folder / "emg.png")


def _cycle(results, side):
    time = comparison_time = results.emg.time
    cycles = results.summary["trial"]["cycles"][side]
    t0, t1 = comparison_time[0], comparison_time[-1]
    for c in cycles_inside(cycles, t0, t1) or cycles_inside(cycles, t0, t1, on_plates=False):
        pct = (time - c["start_s"]) / (c["end_s"] - c["start_s"]) * 100
        return c, pct, (pct >= 0) & (pct <= 100)
    pct = (time - time[0]) / (time[-1] - time[0]) * 100
    return None, pct, np.ones(time.size, bool)


def plot_emg(results, path: Path) -> None:
    plt = pyplot()
    comparison = results.emg
    k = len(comparison.channels)
    ncol = min(4, k)
    nrow = (k + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.6 * ncol, 2.9 * nrow + 0.6), squeeze=False)
    threshold = comparison.settings.get("on_threshold", 0.3)
    quantity = comparison.settings.get("model_quantity", "neural input")
    agreement = {a["channel"]: a for a in comparison.agreement}
    for j, (ax, ch) in enumerate(zip(axes.flat, comparison.channels, strict=False)):
        cycle, pct, mask = _cycle(results, ch.muscle[-1])
        e, m, a = comparison.envelope[mask, j], comparison.neural_input[mask, j], comparison.activation[mask, j]
        x = pct[mask]
        ax.fill_between(x, 0, e, color="0.75", lw=0, label="EMG envelope (measured)")
        ax.plot(x, m, "C3", lw=1.4, label=f"{quantity} (model)")
        ax.plot(x, a, "C3", lw=0.8, ls="--", label="activation (model)")
        # on/off bars under the curves: measured above, modelled below
        for level, curve, color in ((-0.08, e, "0.4"), (-0.16, m, "C3")):
            on = curve > threshold * curve.max() if curve.max() > 0 else np.zeros(curve.shape, bool)
            ax.fill_between(x, level - 0.03, level + 0.03, where=on, color=color, lw=0, step="mid")
        if cycle and cycle.get("foot_off_s") is not None:
            ax.axvline(
                (cycle["foot_off_s"] - cycle["start_s"]) / (cycle["end_s"] - cycle["start_s"]) * 100,
                color="k",
                ls=":",
                lw=0.8,
            )
        ax.set_ylim(-0.22, 1.15)
        ax.set_xlim(x.min(), x.max())
        figures = (agreement.get(ch.channel) or {}).get("cycles") or []
        if figures:
            f = figures[0]
            r = "–" if f["correlation"] is None else f"{f['correlation']:.2f}"
            on = "–" if f["onset_difference_pct"] is None else f"{f['onset_difference_pct']:+.0f}"
            off = "–" if f["offset_difference_pct"] is None else f"{f['offset_difference_pct']:+.0f}"
            text = f"r {r}; on/off agree {100 * f['on_off_agreement']:.0f}%\nonset {on}, offset {off} % cycle (model − EMG)"
        else:
            text = "no complete cycle: no agreement figures"
        ax.text(0.02, 0.97, text, transform=ax.transAxes, fontsize=6, va="top")
        ax.set_title(f"{ch.channel} → {ch.muscle.replace('_', ' ')}", fontsize=8)
        ax.set_xlabel("% gait cycle" + (" (own side)" if cycle else " (of the frames: no complete cycle)"), fontsize=7)
        ax.tick_params(labelsize=6)
    for ax in list(axes.flat)[k:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=6, loc="center right")
    fig.suptitle(
        f"{verdict_line(results)}EMG (measured, grey) and the model's {quantity} (red), each scaled to its maximum; bars: on above "
        f"{100 * threshold:.0f}% of the maximum (EMG upper, model lower); dotted: foot off",
        fontsize=8,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
