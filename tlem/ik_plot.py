"""The picture of an inverse-kinematics result: joint angles and marker residuals over time."""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROWS = ("hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "ankle_angle", "subtalar_angle")


def plot_ik(result, path, flag_mm: float) -> Path:
    """Write a PNG: the leg joint angles (deg, right red, left blue) and, below, the RMS and largest
    marker residual per frame (mm) with the flag threshold ``flag_mm``; frames above it are shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.time
    fig = plt.figure(figsize=(15, 6.5))
    grid = fig.add_gridspec(2, len(ROWS), height_ratios=(1.4, 1.0))
    names = list(result.coordinate_names)
    for i, row in enumerate(ROWS):
        ax = fig.add_subplot(grid[0, i])
        for side, style in (("r", "C3"), ("l", "C0")):
            ax.plot(t, np.degrees(result.coordinates[:, names.index(f"{row}_{side}")]), style, lw=1.2, label=side)
        ax.set_title(row.replace("_", " "), fontsize=9)
        ax.axhline(0, color="0.85", lw=0.8)
        ax.tick_params(labelsize=7)
        if i == 0:
            ax.set_ylabel("angle (deg)")
            ax.legend(fontsize=7)
    ax = fig.add_subplot(grid[1, :])
    flagged = result.rms > flag_mm / 1000
    for k in np.flatnonzero(flagged):
        ax.axvspan(t[max(k - 1, 0)], t[min(k + 1, len(t) - 1)], color="C1", alpha=0.15, lw=0)
    ax.plot(t, 1000 * result.rms, "k", lw=1.2, label="RMS over the markers")
    ax.plot(t, 1000 * result.max, "0.55", lw=1.0, label="largest marker")
    ax.axhline(flag_mm, color="C1", ls="--", lw=1, label=f"flag threshold {flag_mm:g} mm")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("marker residual (mm)")
    ax.set_title(f"marker residuals ({int(flagged.sum())} of {len(t)} frames flagged)", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    ax.tick_params(labelsize=7)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
