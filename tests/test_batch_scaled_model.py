"""A batch scales a subject's model once per worker process and shares it with the subject's trials
(:func:`tlem.pipeline.batch.run_spec`): the trials' results equal those of ``run_gait``, which scales anew."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import tlem.pipeline.batch as batch
import tlem.pipeline.gait as pipeline_gait
from tlem.pipeline.batch import TrialSpec, scaling_hash
from tlem.pipeline.gait import run_gait
from tlem.pipeline.settings import RunSettings

SUBJECT01 = Path(__file__).resolve().parents[1] / "tlem" / "data" / "examples" / "opensim-subject01"


def spec(name: str, window, **kw) -> TrialSpec:
    return TrialSpec(
        name=name,
        subject="subject01",
        trial=SUBJECT01 / "subject01_walk1.trc",
        static=SUBJECT01 / "subject01_static.trc",
        mass=72.6,
        height=1.80,
        time_range=window,
        **kw,
    )


def test_scaling_hash_is_the_subjects_not_the_trials():
    a, b = spec("a", (0.6, 0.8)), spec("b", (1.2, 1.4), settings=RunSettings(criterion="energy"))
    assert scaling_hash(a) == scaling_hash(b)  # another window and another load sharing: the same model
    assert scaling_hash(spec("c", (0.6, 0.8), settings=RunSettings(marker_cutoff_hz=8.0))) != scaling_hash(a)
    assert scaling_hash(TrialSpec(name="d", subject="s", trial=a.trial, mass=72.6)) is None  # no static trial
    assert scaling_hash(TrialSpec(name="e", subject="s", trial=a.trial, static=a.static)) is None  # mass from the file


def test_trials_share_the_scaled_model_and_match_run_gait(monkeypatch):
    calls = []
    original = pipeline_gait.scale_subject  # run_spec imports it where a trial runs

    def counted(*args, **kw):
        calls.append(args)
        return original(*args, **kw)

    monkeypatch.setattr(pipeline_gait, "scale_subject", counted)
    monkeypatch.setattr(batch, "_scaled", batch._scaled.__class__())
    first, second = spec("w0", (0.60, 0.85)), spec("w1", (1.10, 1.35))
    results = [batch.run_spec(first), batch.run_spec(second)]
    assert len(calls) == 1  # scaled once for both trials
    assert results[0].model is results[1].model
    # the timing says which trial scaled it
    assert [r.summary["timing"]["scaling"]["frames"] for r in results] == [1, 0]
    alone = run_gait(second.trial, progress=False, **second.run_arguments())  # scales its own model
    assert alone.summary["timing"]["scaling"]["frames"] == 1
    for table in ("coordinates", "moments", "muscle_forces", "contact_forces"):
        mine, theirs = getattr(results[1], table), getattr(alone, table)
        assert list(mine.columns) == list(theirs.columns)
        np.testing.assert_allclose(mine.to_numpy(float), theirs.to_numpy(float), rtol=0, atol=1e-9, err_msg=table)
    assert results[1].summary["scaling"] == alone.summary["scaling"]  # the same scaling report
