"""Writing ``tlem strength``'s folder: a CSV per coordinate, element contributions, ``strength.png``, ``strength.json``."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from tlem.analyses.strength import DIRECTION_WORDS, StrengthCurve
from tlem.output.folders import atomic_folder
from tlem.output.jsonfile import write_json
from tlem.output.plotting import pyplot


def curve_csv(curve) -> str:
    buffer = io.StringIO()
    buffer.write(
        f"# maximal isometric moment about {curve.coordinate} (N m, magnitudes >= 0); pos = moment in the "
        f"coordinate's positive direction ({' / '.join(DIRECTION_WORDS[curve.coordinate])} = pos / neg)\n"
    )
    buffer.write(
        f"# sigma {curve.sigma_n_cm2} N/cm^2; a = 1, f(v) = 1; other joints (deg): {curve.posture_deg or 'neutral'}; "
        f"tendon lengthening (m): {curve.lengthening_m}\n"
    )
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([f"{curve.coordinate}_deg", "pos_active", "pos_total", "neg_active", "neg_total"])
    for k, angle in enumerate(curve.angles_deg):
        writer.writerow(
            [f"{angle:g}"]
            + [f"{getattr(curve, c)[k]:.4f}" for c in ("pos_active", "pos_total", "neg_active", "neg_total")]
        )
    return buffer.getvalue()


def plot_curves(curves, path: Path, title: str = "") -> None:
    plt = pyplot()

    panels = [(c, d) for c in curves for d in ("pos", "neg")]
    ncol = 4 if len(panels) > 4 else len(panels)
    nrow = (len(panels) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.6 * ncol, 2.9 * nrow), squeeze=False)
    for ax, (c, d) in zip(axes.flat, panels, strict=False):
        label = DIRECTION_WORDS[c.coordinate][0 if d == "pos" else 1]
        ax.plot(c.angles_deg, getattr(c, f"{d}_total"), "k-", lw=1.5, label="active + passive")
        ax.plot(c.angles_deg, getattr(c, f"{d}_active"), "k:", lw=1.5, label="active")
        active_value, active_angle = c.peak(f"{d}_active")
        ax.plot([active_angle], [active_value], "o", color="C3", ms=4)
        ax.annotate(
            f"active peak {active_value:.0f} N·m at {active_angle:.0f}°",
            (active_angle, active_value),
            textcoords="offset points",
            xytext=(4, 4),
            fontsize=6,
            color="C3",
        )
        value, angle = c.peak(f"{d}_total")
        ax.set_title(f"{c.coordinate.removesuffix('_r').removesuffix('_l').replace('_', ' ')}: {label}", fontsize=9)
        ax.set_xlabel(f"{c.coordinate} (deg)", fontsize=8)
        ax.set_ylabel("N·m", fontsize=8)
        ax.tick_params(labelsize=7)
        active_peak = max(getattr(c, f"{d}_active").max(), 1.0)
        if value > 3.0 * active_peak:  # passive force of a stretched antagonist-free agonist explodes
            ax.set_ylim(0, 3.0 * active_peak)
            ax.text(
                0.02,
                0.92,
                f"passive off scale: total {value:.0f} N·m at {angle:.0f}°",
                transform=ax.transAxes,
                fontsize=7,
                color="C3",
            )
        else:
            ax.set_ylim(bottom=0)
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(title or "maximal isometric joint moments", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_strength(
    out: Path, curves: list[StrengthCurve], settings: dict, contributions_at: float | None, title: str
) -> Path:
    """Write the folder atomically; ``settings`` (plain data) becomes ``strength.json``."""
    with atomic_folder(out) as tmp:
        for c in curves:
            (tmp / f"strength_{c.coordinate}.csv").write_text(curve_csv(c))
            if c.contributions is not None:
                rows = sorted(c.contributions.items(), key=lambda kv: -abs(kv[1][2]))
                text = io.StringIO()
                text.write(
                    f"# contributions to the maximal isometric moment about {c.coordinate} at {contributions_at:g} deg "
                    "(N m, signed: + in the coordinate's positive direction); moment arm in m\n"
                )
                w = csv.writer(text, lineterminator="\n")
                w.writerow(["element", "moment_arm_m", "active_Nm", "total_Nm"])
                for name, (r, a, t) in rows:
                    w.writerow([name, f"{r:.5f}", f"{a:.3f}", f"{t:.3f}"])
                (tmp / f"contributions_{c.coordinate}_{contributions_at:g}deg.csv").write_text(text.getvalue())
        plot_curves(curves, tmp / "strength.png", title)
        write_json(tmp / "strength.json", settings)
    return out
