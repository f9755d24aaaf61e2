"""A cohort from result folders with pandas: every complete gait cycle of every trial, mean and SD, one plot.

Each ``tlem run`` folder (and each trial folder of a ``tlem batch``) holds ``cycles.csv``: every complete gait
cycle whose stance is on the plates, 0-100 % in 101 points per side, in long format, one row per value:

    side, cycle, cycle_start_s, cycle_end_s, percent, quantity, variable, unit, value

(``quantity``: angle, moment, moment_per_kg, contact_force, contact_force_bw, muscle_force, activation). This example
reads the tables of the folders it is given (a batch folder counts as its trial folders), stacks them with the
trial's name, the body mass from its ``summary.json``, and plots the hip and knee contact forces (%BW) and the knee
angle: mean and SD over all cycles, one curve per side.

Run: ``python examples/cohort_with_pandas.py RESULT_DIR [RESULT_DIR ...] --out cohort.png``
(``tlem batch tlem/data/examples/session.toml --out batch`` makes a cohort of the bundled trials; a single
``tlem run`` folder works too.)
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

PANELS = [  # (quantity, variable, y label)
    ("contact_force_bw", "hip", "hip contact force (%BW)"),
    ("contact_force_bw", "knee", "knee contact force (%BW)"),
    ("angle", "knee_angle", "knee flexion (deg)"),
]


def is_run(folder: Path) -> bool:
    """A ``tlem run`` result: its cycles.csv beside its summary.json (a batch's ``cohort/`` folder has no summary)."""
    return (folder / "cycles.csv").is_file() and (folder / "summary.json").is_file()


def trial_folders(paths):
    """Result folders among ``paths``: a run's folder, or the trial folders inside a batch folder."""
    for path in map(Path, paths):
        if is_run(path):
            yield path
        else:
            yield from sorted(p.parent for p in path.glob("*/cycles.csv") if is_run(p.parent))


def read_cohort(paths) -> pd.DataFrame:
    tables, found = [], 0
    for folder in trial_folders(paths):
        found += 1
        table = pd.read_csv(folder / "cycles.csv")
        if table.empty:  # a trial without a complete cycle on the plates writes the header only
            print(f"{folder.name}: no complete gait cycle, left out")
            continue
        summary = json.loads((folder / "summary.json").read_text())
        table["trial"] = folder.name
        table["mass_kg"] = summary["inputs"].get("mass_kg")
        tables.append(table)
    if not tables:
        where = ", ".join(map(str, paths))
        raise SystemExit(
            f"no complete gait cycle in the cycles.csv of {where}" if found else f"no cycles.csv in {where}"
        )
    return pd.concat(tables, ignore_index=True)


def mean_and_sd(cohort: pd.DataFrame, quantity: str, variable: str) -> pd.DataFrame:
    """Per side and percent of the cycle: mean, SD and the number of cycles over every trial's cycles."""
    rows = cohort[(cohort.quantity == quantity) & (cohort.variable == variable)]
    return rows.groupby(["side", "percent"])["value"].agg(["mean", "std", "count"]).reset_index()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, default=Path("cohort.png"))
    args = parser.parse_args(argv)

    cohort = read_cohort(args.folders)
    cycles = cohort.groupby(["trial", "side"])["cycle"].nunique()
    print(f"{cohort.trial.nunique()} trial(s), {int(cycles.sum())} cycle(s):\n{cycles.to_string()}")

    fig, axes = plt.subplots(1, len(PANELS), figsize=(4 * len(PANELS), 3.2), constrained_layout=True)
    for ax, (quantity, variable, label) in zip(axes, PANELS, strict=True):
        stats = mean_and_sd(cohort, quantity, variable)
        for side, colour in (("r", "tab:green"), ("l", "tab:red")):
            s = stats[stats.side == side]
            if s.empty:
                continue
            ax.plot(s.percent, s["mean"], color=colour, label=f"{side} ({int(s['count'].iloc[0])} cycles)")
            ax.fill_between(
                s.percent,
                s["mean"] - s["std"].fillna(0),
                s["mean"] + s["std"].fillna(0),
                color=colour,
                alpha=0.2,
                linewidth=0,
            )
        ax.set(xlabel="% gait cycle", ylabel=label, xlim=(0, 100))
        ax.legend(frameon=False, fontsize=8)
    fig.savefig(args.out, dpi=120)
    peaks = cohort[(cohort.quantity == "contact_force_bw") & (cohort.variable == "hip")]
    peaks = peaks.groupby(["trial", "side", "cycle"])["value"].max()
    print(f"hip contact force peak per cycle (%BW):\n{peaks.round(0).to_string()}\nplot: {args.out}")
    return cohort


if __name__ == "__main__":
    main()
