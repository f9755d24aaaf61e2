"""The scenario run (thesis ch. 6 what-if scenarios): the baseline and every scenario of a file on one Motion.

The measured kinematics and joint moments stay those of the one prepared
:class:`tlem.pipeline.gait.Motion` (the thesis's if-then assumption); only the muscles change
(:func:`tlem.analyses.scenarios.apply_scenario`) and the load sharing is solved again for each. The baseline's
ground reactions are ``tlem run``'s (``ground``: ``"auto"``, the plates where they carry a foot and predicted where
it stands off them; ``"plates"``; ``"predict"``); where it predicted any, every scenario shares the baseline's
reactions, measured and predicted, so that the joint moments stay the same.
:func:`tlem.output.scenarios.write_scenario_run` writes the comparison.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from tlem.analyses.scenario_file import ScenarioFile, shipped_dir
from tlem.analyses.scenarios import (
    affected_coordinates,
    apply_scenario,
    direction_angles,
    fill_removed,
    group_forces,
    result_metrics,
    scenario_summary,
    stance_masks,
    strength_comparison,
)
from tlem.pipeline.cycle_views import add_cycle_views
from tlem.pipeline.gait import solve_muscles
from tlem.pipeline.results import Motion, ScenarioRun
from tlem.pipeline.settings import RunSettings
from tlem.stages.ground_prediction import dynamics_with
from tlem.stages.plausibility import predicted_anywhere


def run_scenarios(
    motion: Motion, scenario_file: ScenarioFile, settings: RunSettings | None = None, progress=print, ground="auto"
) -> ScenarioRun:
    """The baseline and every scenario of ``scenario_file`` on one prepared Motion.

    Every scenario is applied (and so checked against the model) before the first load sharing;
    ``progress`` gets one line of text per step.
    """
    settings = settings or RunSettings()
    model = motion.model
    applied = {s.name: apply_scenario(model, s, settings, scenario_file.path) for s in scenario_file.scenarios}
    total = len(applied) + 1
    progress(f"[1/{total}] baseline: load sharing on {motion.time.size} frames")
    baseline = solve_muscles(motion, settings=settings, ground=ground)
    shared = baseline.summary.get("ground_reactions", {})
    if predicted_anywhere(shared):  # the scenarios on the baseline's reactions: the same joint moments
        reactions = list(baseline.ground_reactions)
        motion = dataclasses.replace(
            motion, dynamics=dynamics_with(model, motion.dynamics, reactions), reactions=reactions, lead_in=None
        )
        shared = {**shared, "shared": "the baseline's, measured and predicted (every scenario the same moments)"}
    else:
        shared = "plates"
    results, metrics = {}, {"baseline": result_metrics(baseline, motion, settings)}
    for k, (name, a) in enumerate(applied.items(), start=2):
        progress(f"[{k}/{total}] {name}: {a.scenario.label}")
        r = solve_muscles(
            motion, settings=a.settings, muscles=a.muscles, hill_parameters=a.hill_parameters, ground=shared
        )
        if a.removed:  # the left-out elements back as zero columns: the ranking then has the model's muscle set
            r = add_cycle_views(fill_removed(r, a))
        r.summary["scenario"] = scenario_summary(a)
        results[name] = r
        metrics[name] = result_metrics(r, motion, a.settings)
    changed_forces = {}
    for name, a in applied.items():
        gb = group_forces(baseline, a.changed)
        gs = group_forces(results[name], a.changed)
        changed_forces[name] = {g: {"baseline": gb[g], "scenario": gs[g]} for g in gs}
    progress("strength curves (maximal isometric moments) of the affected joints")
    coords = affected_coordinates(model, list(applied.values()))
    strength = strength_comparison(model, list(applied.values()), coords)
    runs = {"baseline": baseline, **results}
    hip_directions = {
        name: {s: direction_angles(r.contact_forces[[f"hip_{s}_{a}_N" for a in "xyz"]].to_numpy(), s) for s in "rl"}
        for name, r in runs.items()
    }
    return ScenarioRun(
        scenario_file,
        motion,
        settings,
        baseline,
        results,
        applied,
        metrics,
        strength,
        changed_forces,
        file_label=display_path(scenario_file.path),
        stance=stance_masks(motion),
        hip_directions=hip_directions,
    )


def display_path(path) -> str:
    """A shipped scenario file by its name, another one as given (the report's and comparison.json's ``file``)."""
    path = Path(path)
    return path.name if path.parent == shipped_dir() else str(path)
