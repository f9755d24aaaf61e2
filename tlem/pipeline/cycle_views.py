"""What a gait run's results show over each side's gait cycle: the shown cycle, the contact forces' stance peaks
and the muscle ranking (:mod:`tlem.analyses.gait_cycle`, :mod:`tlem.analyses.muscle_ranking`), computed once here
and carried in :class:`tlem.pipeline.results.GaitResults` so that the writers only draw and write them, and the
ranking is in ``results.summary`` without any plot."""

from __future__ import annotations

from tlem.analyses.gait_cycle import contact_stance_peaks, shown_cycle
from tlem.analyses.muscle_ranking import rank_run
from tlem.model.defaults import CONTACT_JOINTS
from tlem.pipeline.results import GaitResults

__all__ = ["add_cycle_views"]


def add_cycle_views(results: GaitResults) -> GaitResults:
    """Fill ``results.shown_cycles``, ``results.stance_peaks`` and ``results.muscle_ranking`` (and the summary's
    ``muscle_ranking``) from its tables and summary; in place, returned. The ranking needs the results' model and
    configurations with one force column per model element (none otherwise: a scenario's own muscle set)."""
    time = results.coordinates.index.to_numpy()
    cycles = results.summary["trial"]["cycles"]
    results.shown_cycles = {s: shown_cycle(cycles[s], time) for s in ("r", "l")}
    results.stance_peaks = contact_stance_peaks(results.contact_forces, results.shown_cycles, CONTACT_JOINTS)
    model = results.model
    results.muscle_ranking = None
    results.summary.pop("muscle_ranking", None)
    if model is not None and results.q is not None and list(model.muscles.names) == list(results.muscle_forces.columns):
        tags = model.muscles.mmodel.tags
        results.muscle_ranking = rank_run(
            model, results.q, results.muscle_forces, list(tags["group"]), list(tags["side"]), results.shown_cycles
        )
        results.summary["muscle_ranking"] = results.muscle_ranking.summary
    return results
