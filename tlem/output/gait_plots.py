"""The gait run's plots, drawn as a gait lab reads them.

* ``angles_moments.png``: joint angles (deg) and internal joint moments (N·m/kg body mass) over each
  side's own gait cycle (the first complete cycle inside the analysed frames, named in the title),
  foot off marked, the directions written on the axes (flexion / extension ...);
* ``contact_forces.png``: hip, knee (tibiofemoral), patellofemoral and ankle contact forces (%BW) over
  the gait cycle, in vivo references where a source gives them (hip: Bergmann 2001's mean peak; knee:
  Hardwick 2006's range), frames the leg's muscles cannot balance shaded (``infeasible_<side>``), the
  first and second stance peaks annotated, swing-phase peaks marked as such;
* ``muscle_forces.png``: forces summed per muscle (the element's ``group`` tag: all parts and elements
  of gluteus medius together), small multiples of the main muscles per joint;
  ``muscle_activations.png`` the same muscles' activations (PCSA-weighted mean of the elements); page
  two, ``muscle_elements.png``, keeps the element heat map;
* ``muscle_ranking.png``: the top muscles per joint and side, ranked by the mean |moment| they carry
  about the joint's main coordinate over the side's cycle (``results.muscle_ranking``,
  :mod:`tlem.analyses.muscle_ranking`; ``summary.json``'s ``muscle_ranking``), their moments drawn beside
  the net joint moment;
* ``emg.png`` (:mod:`tlem.output.emg`).

Each side's cycle, the stance peaks and the ranking are the run's (``results.shown_cycles``,
``results.stance_peaks``, ``results.muscle_ranking``: :mod:`tlem.pipeline.cycle_views`); this module draws them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from tlem.analyses.in_vivo_loads import REFERENCES
from tlem.analyses.muscle_ranking import RANKED
from tlem.errors import TlemError
from tlem.model.muscle_set import group_of
from tlem.output.plotting import TITLE_Y, drawn_aside, fixed_layout, pyplot, top_title

G = 9.81
SIDE_STYLE = (("r", "C3", "right"), ("l", "C0", "left"))

# Bergmann et al. 2001, J Biomech 34:859-871: the average patient's hip peak walking at about 4 km/h (the
# references and their sources: tlem.analyses.in_vivo_loads.REFERENCES).
BERGMANN_2001_PEAK_BW = next(r.peak_bw for r in REFERENCES if r.joint == "hip" and r.label == "Bergmann 2001")

#: the words of a coordinate's positive / negative direction (internal moments follow the same signs)
DIRECTIONS = {
    "hip_flexion": ("flexion", "extension"),
    "hip_adduction": ("adduction", "abduction"),
    "hip_rotation": ("internal rot.", "external rot."),
    "knee_angle": ("flexion", "extension"),
    "ankle_angle": ("dorsiflexion", "plantarflexion"),
}

#: the muscles drawn per joint on ``muscle_forces.png`` (TLEM groups), main actors of walking
MAIN_MUSCLES = {
    "hip": (
        "gluteus_medius",
        "gluteus_maximus",
        "gluteus_minimus",
        "iliacus",
        "psoas_major",
        "adductor_magnus",
        "tensor_fasciae_latae",
        "rectus_femoris",
    ),
    "knee": (
        "vastus_lateralis",
        "vastus_medialis",
        "vastus_intermedius",
        "biceps_femoris",
        "semimembranosus",
        "semitendinosus",
    ),
    "ankle": ("soleus", "gastrocnemius", "tibialis_anterior", "tibialis_posterior", "peroneus_longus"),
}


def references(joint: str):
    """The published walking loads of one joint's instrumented implants (tlem.analyses.in_vivo_loads.REFERENCES)."""
    return tuple(r for r in REFERENCES if r.joint == joint)


def _window(results, side):
    """(cycle dict or None, % cycle of every frame, frames inside the cycle, % cycle of foot off or None): the side's
    shown cycle (``results.shown_cycles``, :class:`tlem.analyses.gait_cycle.ShownCycle`)."""
    view = results.shown_cycles[side]
    return view.cycle, view.pct, view.mask, view.foot_off


def _cycle_words(results) -> str:
    words = []
    for s, _, name in SIDE_STYLE:
        cycle, *_ = _window(results, s)
        words.append(
            f"{name} {cycle['start_s']:.2f}–{cycle['end_s']:.2f} s"
            if cycle
            else f"{name}: no complete cycle (x: % of the frames)"
        )
    return "cycles shown: " + ", ".join(words)


def _x_words(results) -> str:
    """The x axis's words: % of each side's cycle, or % of the frames where a side has no complete cycle."""
    have = [_window(results, s)[0] is not None for s, _, _ in SIDE_STYLE]
    if all(have):
        return "% gait cycle (own side); dotted: foot off"
    if not any(have):
        return "% of the analysed frames (no complete gait cycle)"
    return "% gait cycle (own side; a side without a complete cycle: % of the frames); dotted: foot off"


def verdict_line(results) -> str:
    """The run's verdict for a plot's title (summary.json ``verdict``: :func:`tlem.stages.plausibility.verdict`),
    ending in a line break; empty when the loads pass it (or a summary has none)."""
    title = (results.summary.get("verdict") or {}).get("title", "")
    return f"{title}\n" if title else ""


def _mark_foot_off(ax, foot_off, style):
    if foot_off is not None:
        ax.axvline(foot_off, color=style, ls=":", lw=1)


def flagged_frames(results, side: str) -> np.ndarray:
    """Frames to shade for a side: those its leg's load sharing cannot balance within the muscles' bounds
    (``infeasible_<side>`` of contact_forces.sto, :mod:`tlem.stages.feasibility`); for results without that
    column, the frames with any reserve above the reporting threshold."""
    column = f"infeasible_{side}"
    if column in results.contact_forces:
        return results.contact_forces[column].to_numpy() > 0.5
    reserves = results.reserves.to_numpy()
    if not reserves.size:
        return np.zeros(len(results.reserves), bool)
    return np.abs(reserves).max(axis=1) > results.summary["settings"].get("reserve_report_nm", 1.0)


def _shade(ax, pct, mask, flagged, style):
    if flagged[mask].any():
        ax.fill_between(
            pct[mask], 0, 1, where=flagged[mask], transform=ax.get_xaxis_transform(), color=style, alpha=0.08, lw=0
        )


def angles_moments(results, path: Path) -> None:
    plt = pyplot()
    mass = results.summary["inputs"]["mass_kg"]
    rows = tuple(DIRECTIONS)
    fig, axes = plt.subplots(2, len(rows), figsize=(3.3 * len(rows), 6.2))
    for s, style, name in SIDE_STYLE:
        cycle, pct, mask, foot_off = _window(results, s)
        for i, row in enumerate(rows):
            axes[0, i].plot(pct[mask], results.coordinates[f"{row}_{s}"].to_numpy()[mask], style, label=name)
            axes[1, i].plot(pct[mask], results.moments[f"{row}_{s}_moment"].to_numpy()[mask] / mass, style)
            for ax in axes[:, i]:
                _mark_foot_off(ax, foot_off, style)
    for i, row in enumerate(rows):
        pos, neg = DIRECTIONS[row]
        axes[0, i].set_title(row.replace("_", " ").replace(" angle", ""), fontsize=9, y=TITLE_Y)
        axes[0, i].set_ylabel(f"deg\n↑ {pos}   ↓ {neg}", fontsize=7)
        axes[1, i].set_ylabel(f"N·m/kg (internal)\n↑ {pos}   ↓ {neg}", fontsize=7)
        axes[1, i].set_xlabel("% gait cycle (own side)", fontsize=8)
    for ax in axes.flat:
        ax.tick_params(labelsize=7)
        ax.axhline(0, color="0.85", lw=0.8)
        ax.set_xlim(0, 100)
    axes[0, 0].legend(fontsize=7, title="dotted: foot off", title_fontsize=6)
    top = top_title(
        fig,
        f"{verdict_line(results)}joint angles and internal joint moments per kg body mass ({mass:.1f} kg) — "
        f"{_cycle_words(results)}",
    )
    fixed_layout(fig, left=0.62, right=0.1, bottom=0.45, top=top + 0.3, wspace=0.72, hspace=0.45)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _draw_in_vivo(ax, joint: str) -> None:
    """The published walking peaks of instrumented implants (tlem.analyses.in_vivo_loads): a grey band per
    range, a black line per mean peak, each labelled for the legend."""
    for k, ref in enumerate(references(joint)):
        if ref.range_bw is not None:
            ax.axhspan(
                *ref.range_bw,
                color="0.5",
                alpha=0.12,
                lw=0,
                label=f"in vivo {ref.label}: {ref.range_bw[0]:.0f}–{ref.range_bw[1]:.0f} %BW (n = {ref.subjects})",
            )
        if ref.peak_bw is not None:
            ax.axhline(
                ref.peak_bw,
                color="k",
                ls=("--", "-.", ":")[k % 3],
                lw=0.7,
                label=f"in vivo {ref.label}: mean {ref.peak_bw:.0f} %BW (n = {ref.subjects})",
            )


def contact_forces(results, path: Path) -> None:
    plt = pyplot()
    joints = (("hip", "hip"), ("knee", "knee (tibiofemoral)"), ("patellofemoral", "patellofemoral"), ("ankle", "ankle"))
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.4))
    for ax, (joint, title) in zip(axes, joints, strict=False):
        for s, style, name in SIDE_STYLE:
            column = f"{joint}_{s}_bw"
            if column not in results.contact_forces:
                continue
            cycle, pct, mask, foot_off = _window(results, s)
            values = results.contact_forces[column].to_numpy()
            ax.plot(pct[mask], values[mask], style, label=name)
            _mark_foot_off(ax, foot_off, style)
            _shade(ax, pct, mask, flagged_frames(results, s), style)
            for k, (p, v) in enumerate(results.stance_peaks.get(f"{joint}_{s}", [])):
                ax.plot([p], [v], "v", color=style, ms=4)
                # right above its peak, left below it: the two sides' peaks often coincide
                ax.annotate(
                    f"{'12'[k]}: {v:.0f}",
                    (p, v),
                    textcoords="offset points",
                    xytext=(3, 3) if s == "r" else (3, -9),
                    fontsize=6,
                    color=style,
                )
            if foot_off is not None and cycle:
                swing = np.flatnonzero(mask & (pct > foot_off))
                # past the fall from the stance load: from the first local minimum after foot off
                if swing.size > 2:
                    rise = np.flatnonzero(np.diff(values[swing]) > 0)
                    swing = swing[rise[0] :] if rise.size else swing[:0]
                stance_peak = values[mask & (pct <= foot_off)].max(initial=0)
                if swing.size and values[swing].max() > 0.5 * stance_peak:
                    k = swing[np.argmax(values[swing])]
                    ax.annotate(
                        "swing peak\n(muscles only)",
                        (pct[k], values[k]),
                        textcoords="offset points",
                        xytext=(4, 10),
                        fontsize=6,
                        color=style,
                        ha="left",
                        arrowprops={"arrowstyle": "->", "color": style, "lw": 0.6},
                    )
        _draw_in_vivo(ax, joint)
        ax.set_xlabel(_x_words(results), fontsize=8)
        ax.set_ylabel("contact force (% body weight)", fontsize=8)
        ax.set_title(f"{title} contact force", fontsize=9, y=TITLE_Y)
        ax.set_xlim(0, 100)
        ax.set_ylim(bottom=0)
        if references(joint):  # headroom above the curves for the legend of the in vivo references
            ax.set_ylim(0, ax.get_ylim()[1] * 1.45)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=5.5, loc="upper right")
    top = top_title(
        fig,
        f"{verdict_line(results)}joint contact forces; ▼ 1, 2: first and second stance peaks; swing peak: "
        f"from muscle forces alone, the foot off the ground;\nshaded: frames the muscles cannot balance "
        f"within their bounds (a reserve needed) — {_cycle_words(results)}",
    )
    fixed_layout(fig, left=0.5, right=0.1, bottom=0.45, top=top + 0.3, wspace=0.55)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def group_forces(forces: pd.DataFrame, groups, sides) -> pd.DataFrame:
    """Element forces (N) summed per muscle and side: columns ``<group>_<side>``."""
    keys = [f"{g}_{s}" for g, s in zip(groups, sides, strict=False)]
    summed = forces.T.groupby(np.asarray(keys), sort=False).sum().T
    summed.index = forces.index
    return summed


def group_activations(activations: pd.DataFrame, groups, sides, pcsa) -> pd.DataFrame:
    """Element activations averaged per muscle and side, weighted by PCSA (the share of the muscle's
    cross-section each element stands for): columns ``<group>_<side>``."""
    pcsa = np.asarray(pcsa, float)
    weighted = activations * pcsa
    weights = pd.DataFrame(
        np.broadcast_to(pcsa, activations.shape), index=activations.index, columns=activations.columns
    )
    return group_forces(weighted, groups, sides) / group_forces(weights, groups, sides)


def _has_panel(table: pd.DataFrame, row: int, column: int) -> bool:
    """Whether the small multiples draw a panel at (row, column) of :data:`MAIN_MUSCLES`."""
    if row >= len(MAIN_MUSCLES):
        return False
    names = list(MAIN_MUSCLES.values())[row]
    return column < len(names) and f"{names[column]}_r" in table


def _small_multiples(results, pages) -> None:
    """The main muscles per joint (:data:`MAIN_MUSCLES`), one panel each, per page ``(table, path, unit, title,
    top)`` (``top``: the y axes' upper end, None: from the data). The pages share one figure: its axes are made
    once and each page puts its curves, limits and words into them (making the axes was a third of a page's cost)."""
    plt = pyplot()
    width = max(len(v) for v in MAIN_MUSCLES.values())
    fig, axes = plt.subplots(len(MAIN_MUSCLES), width, figsize=(2.2 * width, 2.1 * len(MAIN_MUSCLES)), squeeze=False)
    curves = {}  # (row, column, side) -> the Line2D of the curve, drawn on the first page and given each page's data
    for number, (table, path, unit, title, top) in enumerate(pages):
        for r, (joint, names) in enumerate(MAIN_MUSCLES.items()):
            for c in range(width):
                ax = axes[r, c]
                if not _has_panel(table, r, c):
                    ax.axis("off")
                    continue
                for s, style, name in SIDE_STYLE:
                    _, pct, mask, foot_off = _window(results, s)
                    values = table[f"{names[c]}_{s}"].to_numpy()[mask]
                    if (r, c, s) in curves:
                        curves[r, c, s].set_ydata(values)
                        continue
                    (curves[r, c, s],) = ax.plot(pct[mask], values, style, lw=1, label=name)
                    _mark_foot_off(ax, foot_off, style)
                    _shade(ax, pct, mask, flagged_frames(results, s), style)
                if number:  # the y limits from this page's curves, as a new axes would find them
                    ax.relim()
                    ax.autoscale(True, axis="y")
                    ax.autoscale_view(scalex=False)
                else:
                    ax.set_title(names[c].replace("_", " "), fontsize=8, y=TITLE_Y)
                    ax.set_xlim(0, 100)
                    ax.set_xticks(range(0, 101, 20))
                    # the x axis (0-100 % of the cycle) is the same in every panel: numbered only where no panel is below
                    ax.tick_params(labelsize=6, labelbottom=not _has_panel(table, r + 1, c))
                    if r == len(MAIN_MUSCLES) - 1:
                        ax.set_xlabel("% gait cycle", fontsize=7)
                ax.set_ylim(bottom=0, top=top)
                if c == 0:
                    ax.set_ylabel(f"{joint}\n{unit}", fontsize=7)
        if not number:
            axes[0, 0].legend(fontsize=6)
        height = top_title(
            fig,
            f"{verdict_line(results)}{title} (dotted: foot off; shaded: frames the side's muscles "
            f"cannot balance within their bounds) — {_cycle_words(results)}",
        )
        fixed_layout(fig, left=0.62, right=0.1, bottom=0.42, top=height + 0.28, wspace=0.45, hspace=0.3)
        fig.savefig(path, dpi=110)
    plt.close(fig)


FORCES_TITLE = "muscle forces, all parts and elements of a muscle summed"
ACTIVATIONS_TITLE = "muscle activations, PCSA-weighted mean of a muscle's elements"


def _forces_page(results, path: Path, groups, sides):
    summed = group_forces(results.muscle_forces, groups, sides)
    return summed, (summed, path, "force (N)", FORCES_TITLE, None)


def _activations_page(results, path: Path, groups, sides, pcsa):
    mean = group_activations(results.activations.clip(0.0, 1.0), groups, sides, pcsa)
    top = min(1.0, max(0.05, float(np.nanmax(mean.to_numpy())) * 1.1))
    return mean, (mean, path, "activation", ACTIVATIONS_TITLE, top)


def muscle_forces(results, path: Path, groups, sides) -> pd.DataFrame:
    """``path``: per-muscle forces (parts summed) over each side's cycle, the main muscles per joint."""
    summed, page = _forces_page(results, path, groups, sides)
    _small_multiples(results, [page])
    return summed


def muscle_activations(results, path: Path, groups, sides, pcsa) -> pd.DataFrame:
    """``path``: per-muscle activations (PCSA-weighted mean of the elements) over each side's cycle."""
    mean, page = _activations_page(results, path, groups, sides, pcsa)
    _small_multiples(results, [page])
    return mean


def muscle_ranking(results, path: Path) -> None:
    """``path``: per ranked coordinate (rows) and side (columns) the ranked muscles' moments about it over the
    side's cycle (``results.muscle_ranking``: :func:`tlem.analyses.muscle_ranking.rank_run`), the net joint moment
    dashed."""
    plt = pyplot()
    mass = results.summary["inputs"]["mass_kg"]
    ranking = results.muscle_ranking
    fig, axes = plt.subplots(len(RANKED), 2, figsize=(11, 3.0 * len(RANKED)), squeeze=False)
    for c, (s, _, side_name) in enumerate(SIDE_STYLE):
        cycle, pct, mask, foot_off = _window(results, s)
        for r, (coordinate, title) in enumerate(RANKED):
            ranked = ranking.summary["sides"][s][coordinate]
            ax = axes[r, c]
            for k, entry in enumerate(ranked):
                ax.plot(
                    pct[mask],
                    ranking.moments[s][coordinate][mask, k] / mass,
                    color=f"C{k}",
                    lw=1.2,
                    label=f"{entry['muscle'].replace('_', ' ')} ({100 * entry['share']:.0f} %)",
                )
            net = f"{coordinate}_{s}_moment"
            if net in results.moments:
                ax.plot(pct[mask], results.moments[net].to_numpy()[mask] / mass, "k--", lw=1, label="net joint moment")
            _mark_foot_off(ax, foot_off, "0.4")
            pos, neg = DIRECTIONS[coordinate]
            ax.axhline(0, color="0.85", lw=0.8)
            ax.set_xlim(0, 100)
            ax.set_title(f"{side_name} {title}: top {len(ranked)} muscles", fontsize=9, y=TITLE_Y)
            ax.set_ylabel(f"N·m/kg\n↑ {pos}   ↓ {neg}", fontsize=7)
            ax.tick_params(labelsize=7)
            ax.legend(fontsize=6, loc="best", ncol=2, framealpha=0.6)
            if r == len(RANKED) - 1:
                ax.set_xlabel(_x_words(results), fontsize=8)
    top = top_title(
        fig,
        f"{verdict_line(results)}top muscles per joint: ranked by the mean |moment| they carry over the cycle "
        f"(in brackets: share of all muscles'); dashed: net joint moment\n{_cycle_words(results)}",
    )
    fixed_layout(fig, left=0.75, right=0.1, bottom=0.45, top=top + 0.3, wspace=0.85, hspace=0.5)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def element_heat_map(results, path: Path) -> None:
    """Page two: every element's force over time."""
    plt = pyplot()
    forces = results.muscle_forces
    time = forces.index.to_numpy()
    fig, ax = plt.subplots(figsize=(10, 9))
    image = ax.imshow(
        forces.to_numpy().T,
        aspect="auto",
        cmap="magma",
        interpolation="nearest",
        extent=[time[0], time[-1], forces.shape[1], 0],
    )
    ticks = np.arange(0, forces.shape[1], 8)
    ax.set_yticks(ticks + 0.5)
    ax.set_yticklabels([forces.columns[i] for i in ticks], fontsize=5)
    ax.set_xlabel("time (s)")
    fig.colorbar(image, ax=ax, label="element force (N)")
    ax.set_title(
        f"{verdict_line(results)}muscle element forces (every 8th element named; per muscle: muscle_forces.png)",
        fontsize=10,
        y=TITLE_Y,
    )
    fixed_layout(
        fig, left=1.45, right=0.75, bottom=0.5, top=0.2 + (verdict_line(results).count("\n") + 1) * 1.25 * 10 / 72
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_plots(results, folder: Path, groups=None, sides=None, aside: bool = True) -> None:
    """Every plot of a gait run into ``folder``. ``groups``/``sides``: the elements' tags (default: the
    element names' muscle, from the results' model). ``muscle_ranking.png`` when the run ranked its muscles
    (``results.muscle_ranking``). ``aside``: the muscle forces and activations drawn in a second process
    meanwhile (:func:`tlem.output.plotting.drawn_aside`; the same files without)."""
    if not results.shown_cycles:
        raise TlemError(
            "these gait results carry no shown cycles (results.shown_cycles): make them with "
            "tlem.pipeline.cycle_views.add_cycle_views before writing them"
        )
    folder = Path(folder)
    if groups is None:
        groups, sides = element_groups(results)
    pages = [_forces_page(results, folder / "muscle_forces.png", groups, sides)[1]]
    if results.model is not None and len(results.model.muscles.names) == results.activations.shape[1]:
        pages.append(
            _activations_page(
                results, folder / "muscle_activations.png", groups, sides, results.model.muscles.hill_parameters().pcsa
            )[1]
        )

    def beside():  # muscle_forces.png and muscle_activations.png (one figure): about half of the drawing
        _small_multiples(results, pages)

    with drawn_aside(beside, aside=aside):
        contact_forces(results, folder / "contact_forces.png")
        angles_moments(results, folder / "angles_moments.png")
        element_heat_map(results, folder / "muscle_elements.png")
        if results.muscle_ranking is not None:
            muscle_ranking(results, folder / "muscle_ranking.png")


def element_groups(results):
    """(groups, sides) of the result's elements: the model's tags, or read from the element names."""
    model = results.model
    if (
        model is not None
        and getattr(model, "muscles", None) is not None
        and list(model.muscles.names) == list(results.muscle_forces.columns)
    ):
        tags = model.muscles.mmodel.tags
        return list(tags["group"]), list(tags["side"])
    # a scenario's own muscle set, or no model: TLEM's names are <part>_<index>_<side>
    groups, sides = [], []
    for name in results.muscle_forces.columns:
        head, _, side = str(name).rpartition("_")
        part = head.rpartition("_")[0] if head.rpartition("_")[2].isdigit() else head
        groups.append(group_of(part))
        sides.append(side)
    return groups, sides
