"""Writing a scenario run (thesis ch. 6 what-if scenarios): ``report.md``, ``comparison.json``, plots and
each run's gait-run folder.

The folder is built under a temporary name and moved into place when complete
(:func:`tlem.output.folders.atomic_folder`). Forces are in N and % body weight, moments in N·m, angles
in degrees, contact forces and their directions in the distal segment's frame (definitions in
:func:`comparison_dict`'s ``conventions``, which the report repeats).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tlem.analyses.scenarios import AppliedScenario
from tlem.output.folders import atomic_folder
from tlem.output.gait import write_results
from tlem.output.jsonfile import write_json
from tlem.output.plotting import pyplot
from tlem.pipeline.results import ScenarioRun


def write_scenario_run(run: ScenarioRun, out, *, gait_outputs: bool = True) -> Path:
    """Write the comparison (report.md, comparison.json, plots) and each run's gait outputs
    (``baseline/``, ``<scenario>/``) atomically: a temporary folder renamed into place."""
    out = Path(out)
    with atomic_folder(out) as tmp:
        if gait_outputs:
            write_results(run.baseline, tmp / "baseline")
            for name, r in run.results.items():
                write_results(r, tmp / name)
        comparison = comparison_dict(run)
        write_json(tmp / "comparison.json", comparison)
        plots = _plots(run, tmp)
        (tmp / "report.md").write_text(report_markdown(run, comparison, plots, gait_outputs))
    return out


def comparison_dict(run: ScenarioRun) -> dict:
    """The content of ``comparison.json``: the inputs, each scenario's changes, the metrics of every run
    (:func:`tlem.analyses.scenarios.result_metrics`), the changed muscles' forces (N), the strength-curve
    peaks (N·m at deg) and the conventions; plain data (it writes nothing)."""
    s = run.baseline.summary
    strength = {}
    for c, curves in run.strength.items():
        strength[c] = {name: {"pos_active_peak_Nm": cv.peak("pos_active")[0],
                              "pos_active_peak_at_deg": cv.peak("pos_active")[1],
                              "neg_active_peak_Nm": cv.peak("neg_active")[0],
                              "neg_active_peak_at_deg": cv.peak("neg_active")[1],
                              "sigma_n_cm2": cv.sigma_n_cm2}
                       for name, cv in curves.items()}
    forces = {name: {g: {"baseline_peak_N": float(v["baseline"].max()), "scenario_peak_N": float(v["scenario"].max()),
                         "baseline_mean_N": float(v["baseline"].mean()), "scenario_mean_N": float(v["scenario"].mean())}
                     for g, v in groups.items()}
              for name, groups in run.changed_forces.items()}
    return {
        "title": run.file.title, "file": run.file_label, "description": run.file.description,
        "mrc_fractions": list(run.file.mrc_fractions), "mrc_source": run.file.mrc_source,
        "inputs": s["inputs"], "settings": s["settings"],
        # the baseline's ground reactions (--grf), which every scenario shares where it predicted any
        "ground_reactions": {k: v for k, v in s.get("ground_reactions", {}).items() if k in ("grf", "source")},
        "trial": {k: s["trial"][k] for k in ("frames", "start_s", "end_s", "dt_s")},
        "scenarios": {name: run.results[name].summary["scenario"] for name in run.applied},
        "metrics": run.metrics, "changed_muscle_forces": forces, "strength": strength,
        "equilibrium_check_max_Nm": {"baseline": s["equilibrium_check_max_Nm"],
                                     **{n: r.summary["equilibrium_check_max_Nm"] for n, r in run.results.items()}},
        "conventions": {
            "contact_forces": "force of the proximal on the distal segment at the joint centre, in the distal "
                              "segment's frame; %BW of the subject's weight",
            "direction_angles": "degrees, mean ± SD over the side's stance frames (vertical GRF > 5 %BW): frontal "
                                "atan2(F_lateral, -F_y), sagittal atan2(F_anterior, -F_y), transverse "
                                "atan2(F_anterior, F_lateral), in the distal segment frame (after Bergmann et al. "
                                "2001; thesis ch. 6 Table 3)",
            "physeal_moment": "r x F_hip, r from the hip centre to midway between it and the greater trochanter "
                              "(femur frame, thesis ch. 6.2.6); % body weight x height",
            "reserves": f"reserve actuator torque beyond {run.settings.reserve_report_nm} N·m: the muscles cannot "
                        "produce the measured moment there",
            "strength": "maximal isometric moments (thesis ch. 4 eq. 9-10), sigma 27 N/cm² (ch. 4.2.2) times the "
                        "scenario's specific-tension ratio, postures of thesis ch. 4 Figure 2",
        },
    }


def _names_runs(run):
    return ["baseline", *run.results]


def _plots(run: ScenarioRun, folder: Path) -> list[tuple[str, str]]:
    plt = pyplot()
    plots = []
    time = run.baseline.coordinates.index.to_numpy()
    runs = {"baseline": run.baseline, **run.results}
    styles = {name: dict(color="k" if name == "baseline" else f"C{i}", lw=1.6 if name == "baseline" else 1.3,
                         ls="-" if name == "baseline" else "--")
              for i, name in enumerate(runs)}
    stance = run.stance
    # contact forces
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for row, joint in enumerate(("hip", "knee")):
        for col, s in enumerate("rl"):
            ax = axes[row, col]
            for name, r in runs.items():
                ax.plot(time, r.contact_forces[f"{joint}_{s}_bw"], label=name, **styles[name])
            ax.fill_between(time, 0, 1, where=stance[s], transform=ax.get_xaxis_transform(), color="0.92", lw=0)
            ax.set_title(f"{joint} contact force, {'right' if s == 'r' else 'left'} (grey: stance)", fontsize=9)
            ax.set_ylabel("% body weight")
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "contact_forces.png", dpi=100)
    plt.close(fig)
    plots.append(("contact_forces.png", "Hip and knee contact force magnitudes, baseline and scenarios"))
    # hip direction angles
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharex=True)
    for row, s in enumerate("rl"):
        for col, plane in enumerate(("frontal", "sagittal", "transverse")):
            ax = axes[row, col]
            for name in runs:
                a = run.hip_directions[name][s][plane]
                ax.plot(time[stance[s]], a[stance[s]], ".", ms=3, label=name, color=styles[name]["color"])
            ax.set_title(f"hip {'right' if s == 'r' else 'left'}: {plane} angle (stance)", fontsize=9)
            ax.set_ylabel("deg")
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "hip_force_direction.png", dpi=100)
    plt.close(fig)
    plots.append(("hip_force_direction.png", "Direction angles of the hip contact force (thesis ch. 6 Table 3)"))
    # physeal moment
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
    for ax, s in zip(axes, "rl", strict=False):
        for name, r in runs.items():
            m = r.contact_forces[[f"physeal_moment_{s}_{a}_Nm" for a in "xyz"]].to_numpy()
            ax.plot(time, np.linalg.norm(m, axis=1), label=name, **styles[name])
        ax.set_title(f"physeal moment magnitude, {'right' if s == 'r' else 'left'}", fontsize=9)
        ax.set_xlabel("time (s)")
    axes[0].set_ylabel("N·m")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "physeal_moment.png", dpi=100)
    plt.close(fig)
    plots.append(("physeal_moment.png", "Physeal moment (thesis ch. 6.2.6)"))
    # changed muscle forces
    groups = sorted({g for v in run.changed_forces.values() for g in v})
    if groups:
        fig, axes = plt.subplots(len(groups), 1, figsize=(10, 2.4 * len(groups)), sharex=True, squeeze=False)
        for ax, g in zip(axes[:, 0], groups, strict=False):
            done_base = False
            for name, v in run.changed_forces.items():
                if g not in v:
                    continue
                if not done_base:
                    ax.plot(time, v[g]["baseline"], label="baseline", **styles["baseline"])
                    done_base = True
                ax.plot(time, v[g]["scenario"], label=name, **styles[name])
            ax.set_title(f"{g}: summed element force", fontsize=9)
            ax.set_ylabel("N")
            ax.legend(fontsize=7)
        axes[-1, 0].set_xlabel("time (s)")
        fig.tight_layout()
        fig.savefig(folder / "changed_muscle_forces.png", dpi=100)
        plt.close(fig)
        plots.append(("changed_muscle_forces.png", "Forces of the changed muscles"))
    # reserves
    coords = list(run.baseline.reserves.columns)
    fig, axes = plt.subplots(2, 5, figsize=(15, 5.5), sharex=True)
    for ax, c in zip(axes.flat, coords, strict=False):
        for name, r in runs.items():
            ax.plot(time, r.reserves[c], label=name, **styles[name])
        ax.set_title(c.removesuffix("_reserve"), fontsize=8)
    axes[0, 0].set_ylabel("reserve N·m")
    axes[1, 0].set_ylabel("reserve N·m")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(folder / "reserves.png", dpi=100)
    plt.close(fig)
    plots.append(("reserves.png", "Reserve torques (what the muscles cannot produce)"))
    # strength curves
    if run.strength:
        coords = list(run.strength)
        fig, axes = plt.subplots(1, len(coords), figsize=(3.6 * len(coords), 3.6), squeeze=False)
        for ax, c in zip(axes[0], coords, strict=False):
            for name, cv in run.strength[c].items():
                st = styles[name]
                ax.plot(cv.angles_deg, cv.pos_active, color=st["color"], ls=st["ls"], lw=st["lw"], label=f"{name} +")
                ax.plot(cv.angles_deg, -cv.neg_active, color=st["color"], ls=st["ls"], lw=st["lw"] * 0.7)
            ax.axhline(0, color="0.8", lw=0.8)
            ax.set_title(f"{c}: max isometric moment", fontsize=8)
            ax.set_xlabel("angle (deg)")
        axes[0, 0].set_ylabel("N·m (+: positive direction, -: negative)")
        axes[0, 0].legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(folder / "strength_curves.png", dpi=100)
        plt.close(fig)
        plots.append(("strength_curves.png", "Maximal isometric moments before and after (thesis ch. 4)"))
    return plots


def _transfer_lines(a: AppliedScenario) -> list[str]:
    """One line per distinct new path (the right side's points; the left side is mirrored)."""
    groups: dict[str, list[str]] = {}
    for e, t in a.transfers.items():
        if not e.endswith("_r") and e[:-2] + "_r" in a.transfers:
            continue
        parts = [f"{k}: `{v['frame']}` {v['position_m']} m" for k, v in t.items() if k in ("origin", "insertion")]
        if "via" in t:
            parts.append("via: " + ("; ".join(f"`{v['frame']}` {v['position_m']} m" for v in t["via"]) or "none"))
        parts.append(f"wrapping cylinder: {t.get('wrap') or 'none'}")
        groups.setdefault("; ".join(parts), []).append(e)
    lines = []
    for text, members in groups.items():
        mirrored = [m for m in members if m.endswith("_r") and m[:-2] + "_l" in a.transfers]
        lines.append(f"  - new path of {len(members)} element(s){' (and their left mirror images)' if mirrored else ''}"
                     f": {text}")
    retension = {e: t["neutral_length_change_m"] for e, t in a.transfers.items() if "neutral_length_change_m" in t}
    if retension:
        v = np.array(list(retension.values())) * 100
        lines.append(f"  - tendon re-tensioned (same fibre length in the neutral posture): {v.min():+.1f} to "
                     f"{v.max():+.1f} cm per element (comparison.json lists each)")
    return lines


def _pm(stats, digits=1):
    if stats["mean"] is None:
        return "–"
    return f"{stats['mean']:.{digits}f} ± {stats['sd']:.{digits}f}"


def report_markdown(run: ScenarioRun, comparison: dict, plots, gait_outputs=True) -> str:
    """``report.md``: the scenarios and the comparison tables (contact forces %BW and deg, physeal moment
    % body weight x height, reserves N·m, muscle forces N, strength peaks N·m) from ``comparison``
    (:func:`comparison_dict`), with ``plots`` as (file name, caption) pairs."""
    m = run.metrics
    names = _names_runs(run)
    s = run.baseline.summary
    st = s["settings"]
    lines = [f"# {run.file.title}", ""]
    if run.file.description:
        lines += [run.file.description.strip(), ""]
    lines += [
        f"Trial `{Path(s['inputs']['trial']).name}`, {s['trial']['frames']} frames "
        f"({s['trial']['start_s']:.2f}–{s['trial']['end_s']:.2f} s), {s['inputs']['mass_kg']:.1f} kg; "
        f"load sharing: {st['criterion']} criterion, {st['bounds'].upper()} bounds, sigma {st['sigma_n_cm2']} N/cm². "
        "The kinematics and the joint moments are the measured ones for every run (the thesis's if-then "
        "assumption, ch. 6.4.3): only the muscles change.", "",
        f"Scenario file: `{Path(run.file.path).name}`. MRC grade → F_max fraction: "
        f"{', '.join(f'{g}: {f:g}' for g, f in enumerate(run.file.mrc_fractions))} ({run.file.mrc_source}).", ""]
    if s.get("warnings"):  # the trial's: every run shares its motion (docs/plausibility.md)
        lines += ["## The trial's warnings", "", "Every run below shares this motion, so these apply to all of them "
                  "(the baseline's `summary.json`, `warnings`):", ""]
        lines += [f"- {w}" for w in s["warnings"]] + [""]
    lines += ["## Scenarios", ""]
    for name, a in run.applied.items():
        lines.append(f"- **{name}** — {a.scenario.label}")
        if a.scenario.description:
            lines.append(f"  {a.scenario.description.strip()}")
        for c in a.scenario.changes:
            desc = ", ".join(f"{k} = {v}" for k, v in c.values.items() if k not in ("origin", "insertion", "via"))
            lines.append(f"  - {c.kind} of {', '.join(c.muscles) or 'all elements'}: {desc}")
        lines += _transfer_lines(a)
        for note in a.notes:
            lines.append(f"  - {note}")
    lines += ["", "## Joint contact forces", "",
              "Peak magnitude over the window (%BW), and direction angles of the force on the distal segment, "
              "mean ± SD over the side's stance (deg; definitions below).", "",
              "| run | joint | peak %BW (window) | peak %BW per complete cycle | mean stance %BW | frontal | sagittal | "
              "transverse |",
              "|---|---|---:|---:|---:|---:|---:|---:|"]
    for joint in ("hip_r", "hip_l", "knee_r", "knee_l"):
        for name in names:
            c = m[name]["contact"][joint]
            a = c["angles_stance_deg"]
            cycles = ", ".join(f"{x:.0f}" for x in c["peak_per_cycle_bw"]) or "–"
            lines.append(f"| {name} | {joint} | {c['peak_bw']:.0f} | {cycles} | {c['mean_stance_bw']:.0f} | {_pm(a['frontal'])} | "
                         f"{_pm(a['sagittal'])} | {_pm(a['transverse'])} |")
    lines += ["", "Thesis ch. 6 Table 3 (healthy children, hip, normal walking): frontal 16.6–19.1°, sagittal "
                  "6.2–7.8°, transverse 14.2–22.2° (means); Bergmann et al. 2001: 238 %BW peak at about 4 km/h.", "",
              "Read with the reserve table below: a reserve torque acts on the joint without compressing it, so "
              "where a scenario needs more reserve than the baseline its contact force misses the part that a "
              "muscle would have had to add — a lower contact force there is a sign that the muscles fall short, "
              "not a benefit.",
              "", "## Physeal moment", "",
              "Mean ± SD over stance, % body weight × height, femur frame (thesis ch. 6.2.6, Table 4 normalises "
              "to weight and length); peak magnitude in N·m.", "",
              "| run | side | x | y | z | peak N·m |", "|---|---|---:|---:|---:|---:|"]
    for s in "rl":
        for name in names:
            p = m[name]["physeal"][s]
            q = p["stance_pct_bw_height"]
            lines.append(f"| {name} | {s} | {_pm(q['x'], 2)} | {_pm(q['y'], 2)} | {_pm(q['z'], 2)} | {p['peak_Nm']:.0f} |")
    lines += ["", "## Reserve use", "",
              f"Frames (of {m['baseline']['frames']}) where a reserve torque beyond "
              f"{run.settings.reserve_report_nm} N·m was needed, i.e. the muscles could not produce the measured "
              "moment; largest |reserve| in N·m.", "",
              "| coordinate | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
    for coord in m["baseline"]["reserves"]:
        cells = [f"{m[n]['reserves'][coord]['frames']} ({m[n]['reserves'][coord]['max_abs_Nm']:.1f})" for n in names]
        lines.append(f"| {coord} | " + " | ".join(cells) + " |")
    lines.append("| any coordinate | " + " | ".join(str(m[n]["reserves_total_frames"]) for n in names) + " |")
    lines += ["", "## Forces of the changed muscles", "",
              "Summed over each group's elements (N).", "",
              "| scenario | group | baseline peak | scenario peak | baseline mean | scenario mean |",
              "|---|---|---:|---:|---:|---:|"]
    for name, groups in comparison["changed_muscle_forces"].items():
        for g, v in groups.items():
            lines.append(f"| {name} | {g} | {v['baseline_peak_N']:.0f} | {v['scenario_peak_N']:.0f} | "
                         f"{v['baseline_mean_N']:.0f} | {v['scenario_mean_N']:.0f} |")
    if comparison["strength"]:
        lines += ["", "## Maximal isometric moments", "",
                  "Peaks of the active maximal isometric moment curves (thesis ch. 4 eq. 9–10, sigma 27 N/cm², "
                  "postures of ch. 4 Figure 2), in the coordinate's positive (+) and negative (−) direction, "
                  "N·m (at deg).", "",
                  "| coordinate | run | + peak | − peak |", "|---|---|---:|---:|"]
        for c, runs in comparison["strength"].items():
            for name, v in runs.items():
                lines.append(f"| {c} | {name} | {v['pos_active_peak_Nm']:.0f} ({v['pos_active_peak_at_deg']:.0f}) | "
                             f"{v['neg_active_peak_Nm']:.0f} ({v['neg_active_peak_at_deg']:.0f}) |")
    lines += ["", "## Plots", ""]
    for f, caption in plots:
        lines += [f"![{caption}]({f})", ""]
    lines += ["## Definitions", ""]
    for k, v in comparison["conventions"].items():
        lines.append(f"- {k.replace('_', ' ')}: {v}")
    eq = comparison["equilibrium_check_max_Nm"]
    lines += ["", "Equilibrium check (torques left on the balanced coordinates minus reserves, every frame): "
                  + ", ".join(f"{k} {v:.1e} N·m" for k, v in eq.items()) + ".", ""]
    if gait_outputs:
        lines += ["Each run's full gait outputs (tables, plots, summary.json, viewer.npz) are in the subfolders "
                  + ", ".join(f"`{n}/`" for n in names) + ".", ""]
    return "\n".join(lines)
