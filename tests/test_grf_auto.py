"""--grf auto (issue 32): the plates where they carry a foot, predicted where a foot stands off them; and the run's
ground reactions written in OpenSim's ground-reaction layout (tlem/output/ground_reactions.py)."""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from tlem.errors import TlemError
from tlem.io.opensim import read_grf, read_table
from tlem.output.ground_reactions import write_ground_reactions
from tlem.pipeline.gait import run_gait, solve_muscles
from tlem.stages.inverse_dynamics import GroundReaction

EXAMPLE = Path(str(resources.files("tlem") / "data" / "examples" / "opensim-subject01"))
OFF_PLATE = (1.2, 2.2)  # s: the left foot's plate "missing" (its stance 1.25-2.02 s)


@pytest.fixture(scope="module")
def auto_run(tmp_path_factory):
    """subject01 with the left foot's plate zeroed in OFF_PLATE (the foot steps beside the plate), 0.9-1.8 s."""
    folder = tmp_path_factory.mktemp("auto")
    for name in ("subject01_walk1.trc", "subject01_walk1_grf.xml"):
        shutil.copy(EXAMPLE / name, folder / name)
    lines = (EXAMPLE / "subject01_walk1_grf.mot").read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    names = lines[k + 1].split("\t")
    left = [j for j, c in enumerate(names) if c.startswith("1_")]  # calcn_l in the ExternalLoads .xml
    rows = []
    for line in lines[k + 2 :]:
        v = line.split("\t")
        if OFF_PLATE[0] <= float(v[0]) <= OFF_PLATE[1]:
            v = [("0" if j in left else x) for j, x in enumerate(v)]
        rows.append("\t".join(v))
    (folder / "subject01_walk1_grf.mot").write_text("\n".join(lines[: k + 2] + rows) + "\n")

    def run(grf=None):
        return run_gait(
            folder / "subject01_walk1.trc",
            static=EXAMPLE / "subject01_static.trc",
            mass=72.6,
            height=1.80,
            time_range=(0.9, 1.8),
            grf=grf,
            progress=False,
        )

    return run(), run("plates")


def test_auto_keeps_the_plates_where_they_carry_and_predicts_elsewhere(auto_run):
    r, plates = auto_run
    g = r.summary["ground_reactions"]
    assert g["grf"] == "auto" and g["source"].startswith("measured (plates) where")
    time = r.coordinates.index.to_numpy()
    predicted = {s: np.asarray(v, bool) for s, v in g["predicted_frames"].items()}
    reactions = {gr.side: gr for gr in r.ground_reactions}
    measured = {gr.side: gr for gr in plates.ground_reactions}
    # the right foot's plate carries it in its stance: measured there, to the newton
    carried = np.nan_to_num(measured["r"].force[:, 1]) > 20.0
    assert carried.sum() > 10 and not predicted["r"][carried].any()
    np.testing.assert_allclose(reactions["r"].force[carried], measured["r"].force[carried], atol=1e-9)
    # the left foot off its plate: predicted in its whole stance, and it carries the body there
    off = (time >= 1.3) & (time <= 1.8)
    assert predicted["l"][off].all()
    assert g["unmeasured_stance_frames"]["l"] >= 0.1 / np.median(np.diff(time))
    total = reactions["r"].force[:, 1] + reactions["l"].force[:, 1]
    single = off & (np.nan_to_num(measured["r"].force[:, 1]) < 20.0)
    assert single.sum() > 5
    assert np.mean(total[single]) / (72.6 * 9.81) == pytest.approx(1.0, abs=0.25)
    # the warnings of a foot off the plates (unsupported frames, a residual above body weight) are gone
    offplate = ("plates do not measure", "measured loads do not carry this body")
    assert any(any(w in text for w in offplate) for text in plates.summary["warnings"])
    assert not any(any(w in text for w in offplate) for text in r.summary["warnings"])


def test_plates_carrying_every_stance_keep_todays_run():
    """subject01's own plates carry every stance: --grf auto is the plate-driven run (and says so)."""
    r = run_gait(
        EXAMPLE / "subject01_walk1.trc",
        static=EXAMPLE / "subject01_static.trc",
        mass=72.6,
        height=1.80,
        time_range=(0.9, 1.8),
        progress=False,
    )
    g = r.summary["ground_reactions"]
    assert g == {"source": "measured (plates)", "grf": "auto"}


def test_a_motion_without_a_floor_is_one_error_naming_the_trial(tlem_model):
    """--grf auto finds the floor from the feet's motion before the load sharing (unmeasured_stance). A motion in
    which no foot is ever slow (a TRC whose markers were shifted by a lost field) ended in floor_motion's ValueError
    traceback; now a TlemError naming the trial, as --grf predict's contact actuators already gave."""
    n = 5
    q = np.tile(tlem_model.neutral_configuration(), (n, 1))
    v = np.zeros((n, tlem_model.pin_model.nv))
    v[:, 1] = 1.0  # the whole body rising at 1 m/s: no frame in which a foot is slow
    motion = SimpleNamespace(
        model=tlem_model, dynamics=SimpleNamespace(q=q, v=v), trial=SimpleNamespace(path=Path("walk.trc"))
    )
    with pytest.raises(TlemError, match=r"^walk\.trc: no frame in which a foot is slower .* floor cannot be found"):
        solve_muscles(motion, ground="auto")


def test_ground_reactions_mot_round_trips_in_opensims_layout(tmp_path):
    """The .mot has OpenSim's subject01 ground-reaction columns (plus the predicted markers), and tlem's OpenSim
    reader, given the .xml written beside it, reads back the same forces, centres of pressure and free moments."""
    n = 40
    time = np.linspace(0.0, 0.39, n)
    rng = np.random.default_rng(3)
    reactions = []
    for side, x0 in (("r", 0.3), ("l", 0.9)):
        force = np.column_stack([rng.normal(0, 50, n), 600 + rng.normal(0, 50, n), rng.normal(0, 20, n)])
        cop = np.column_stack([x0 + rng.normal(0, 0.05, n), np.zeros(n), rng.normal(0, 0.05, n)])
        free = np.column_stack([np.zeros(n), rng.normal(0, 3, n), np.zeros(n)])
        force[:5] = 0.0  # swing
        cop[:5], free[:5] = np.nan, 0.0
        reactions.append(GroundReaction(side, force, cop, free))
    flags = {"r": np.arange(n) % 2 == 0, "l": np.zeros(n, bool)}
    mot = write_ground_reactions(tmp_path, time, reactions, flags, {"trial": "test"})
    ours = set(read_table(mot).names)
    opensims = set(read_table(EXAMPLE / "subject01_walk1_grf.mot").names)
    assert ours - opensims == {"predicted_r", "predicted_l"} and opensims <= ours
    np.testing.assert_array_equal(read_table(mot).column("predicted_r"), flags["r"].astype(float))
    plates, _ = read_grf(mot, tmp_path / "ground_reactions.xml")
    by_side = {p.side: p for p in plates}
    assert set(by_side) == {"right", "left"}
    for gr in reactions:
        p = by_side["right" if gr.side == "r" else "left"]
        np.testing.assert_allclose(p.force, gr.force, atol=1e-6)
        loaded = gr.force[:, 1] > 20.0
        np.testing.assert_allclose(p.cop[loaded], gr.cop[loaded], atol=1e-6)
        np.testing.assert_allclose(p.free_moment[loaded], gr.free_moment[loaded], atol=1e-5)


def test_the_viewer_draws_predicted_reactions_as_their_own_arrow(tmp_path):
    """A foot's predicted frames (viewer.npz ``grf_predicted_<side>``) go to a second arrow in its own colour: per
    frame exactly one of the two arrows carries the force, and the flags survive the file."""
    import dataclasses

    from helpers.viewer import default_model, synthetic_walk

    from tlem.output.viewer_file import load_results, save_results
    from tlem.viewer.scene import FORCE_COLOURS, FORCE_SCALE, collect_frames

    model = default_model()
    walk = synthetic_walk(model, n_frames=4)
    flags = np.array([True, False, True, False])
    grf = {s: dict(g) for s, g in walk.ground_reactions.items()}
    grf["r"]["predicted"] = flags
    walk = dataclasses.replace(walk, ground_reactions=grf)
    save_results(tmp_path, walk)
    back = load_results(tmp_path)
    np.testing.assert_array_equal(back.ground_reactions["r"]["predicted"], flags)
    assert "predicted" not in back.ground_reactions["l"]
    forces = collect_frames(model, back.q, back).forces
    measured, predicted = forces["grf_r"][1], forces["grfpredicted_r"][1]
    expected = np.asarray(walk.ground_reactions["r"]["force"], float) * FORCE_SCALE
    np.testing.assert_allclose(measured + predicted, expected, atol=1e-12)
    assert np.all(predicted[~flags] == 0) and np.all(measured[flags] == 0)
    assert "grfpredicted_l" not in forces and FORCE_COLOURS["grfpredicted"] != FORCE_COLOURS["grf"]


def test_opensim_reads_the_ground_reactions(tmp_path):
    """OpenSim's own readers take the .mot (the predicted_* columns included) and the ExternalLoads .xml."""
    osim = pytest.importorskip("opensim")
    osim.Logger.setLevelString("error")
    n = 10
    time = np.linspace(0.0, 0.09, n)
    force = np.tile([10.0, 700.0, 5.0], (n, 1))
    reactions = [
        GroundReaction(s, force, np.tile([x, 0.0, 0.1], (n, 1)), np.zeros((n, 3))) for s, x in (("r", 0.2), ("l", 0.8))
    ]
    mot = write_ground_reactions(tmp_path, time, reactions, {"r": np.ones(n, bool), "l": np.zeros(n, bool)}, {})
    storage = osim.Storage(str(mot))
    assert storage.getSize() == n and storage.getColumnLabels().getSize() == 21
    loads = osim.ExternalLoads(str(tmp_path / "ground_reactions.xml"), True)
    assert loads.getSize() == 2 and loads.getDataFileName() == mot.name
    right = osim.ExternalForce.safeDownCast(loads.get(0))
    assert (right.get_force_identifier(), right.get_applied_to_body()) == ("ground_force_v", "foot_r")
    table = osim.TimeSeriesTable(str(mot))
    column = table.getDependentColumn("1_ground_force_vy").to_numpy()
    np.testing.assert_allclose(column, 700.0)


def test_unmeasured_runs_cut_by_the_trial_count_whatever_their_length():
    """A short run of a foot off the plates is a plate's stance edge inside the trial, but a contact the trial's
    first or last frame cuts lasts longer than what is seen of it: it is kept (the c3d.org trial's window)."""
    from tlem.stages.ground_prediction import long_runs

    dt, min_s = 0.02, 0.1  # 5 frames make 0.1 s
    mask = np.zeros(30, bool)
    mask[0:3] = True  # cut by the first frame: kept
    mask[8:11] = True  # 3 frames inside: dropped
    mask[14:19] = True  # 5 frames inside: kept
    mask[28:30] = True  # cut by the last frame: kept
    kept = long_runs(mask, dt, min_s)
    expected = np.zeros(30, bool)
    expected[0:3] = expected[14:19] = expected[28:30] = True
    np.testing.assert_array_equal(kept, expected)
    assert not long_runs(np.zeros(7, bool), dt, min_s).any()
    assert long_runs(np.ones(2, bool), dt, min_s).all()  # one run touching both ends


def test_a_stance_split_by_a_frame_below_full_strength_still_counts():
    """A foot's stance off the plates counts by its full-strength frames over the whole contact episode: one frame
    at 0.996 (the c3d.org trial's right foot at 2.14 s) no longer splits 0.12 s of stance into runs too short to count,
    while a plate's stance edge (a few full frames before the plate reads) still does not count."""
    from tlem.stages.ground_prediction import long_runs

    dt, min_s = 0.02, 0.1
    standing = np.zeros(30, bool)
    standing[10:14] = standing[15:17] = True  # 4 + 2 frames at full strength, one frame between just below it
    episode = np.zeros(30, bool)
    episode[8:19] = True  # the frames with a contact of nonzero strength no plate carries
    assert not long_runs(standing, dt, min_s).any()  # counted per run of full strength: two runs too short
    np.testing.assert_array_equal(long_runs(standing, dt, min_s, within=episode), standing)
    edge = np.zeros(30, bool)
    edge[24:26] = True  # two full frames before a plate takes the foot at frame 27
    within = np.zeros(30, bool)
    within[22:27] = True
    assert not long_runs(edge, dt, min_s, within=within).any()


@pytest.fixture(scope="module")
def sample03_auto():
    """The bundled c3d.org Plug-in Gait trial (64 kg), --grf auto: most of its steps miss the plates, and its pelvis
    loses both ASIS markers from 2.28 s to the end."""
    sample = Path(str(resources.files("tlem") / "data" / "examples" / "c3dorg-sample03" / "gait-pig.c3d"))
    return run_gait(sample, mass=64.0, progress=False)


def test_the_c3d_org_trials_off_plate_stances_are_predicted_and_its_residuals_judged_where_measured(sample03_auto):
    """Issue 32's done-when on the c3d.org trial: the right foot's stance off the plates at 2.04-2.20 s is predicted
    (one frame of it at a strength factor of 0.996 had left it unpredicted, 700 N of body weight on the pelvis's
    residual), and the pelvis residual is judged on the frames whose motion is measured: its warning ("the measured
    loads do not carry this body") is gone, a note names the frames where the pelvis has lost its markers (and one
    filter period before), where the residual reaches thousands of newtons. The contact forces' warning says its
    peaks lie in those frames."""
    r = sample03_auto
    time = r.coordinates.index.to_numpy()
    predicted = {s: np.asarray(v, bool) for s, v in r.summary["ground_reactions"]["predicted_frames"].items()}
    stance = (time >= 2.04) & (time <= 2.18)
    assert predicted["r"][stance].all()
    assert not any("measured loads do not carry this body" in w for w in r.summary["warnings"])
    notes = [f for f in r.summary["plausibility"] if f["check"] == "pelvis_residuals"]
    assert [f["level"] for f in notes] == ["note"]
    judged, _, unjudged = notes[0]["message"].partition("not judged: up to ")
    assert float(judged.split("force ")[1].split(" N")[0]) < 64.0 * 9.81  # below body weight where measured
    assert float(unjudged.split(" N")[0]) > 2 * 64.0 * 9.81 and "2.12-2.82 s" in unjudged
    assert "pelvis residual" not in " ".join(r.summary["verdict"]["lines"])
    contact = [w for w in r.summary["warnings"] if w.startswith("joint contact forces above")]
    assert contact and "(where a segment is not measured)" in contact[0]


def test_each_cycle_says_what_carried_its_stance(sample03_auto):
    """summary.json's cycles say what carried each stance (``stance_reactions``): the plates ("measured"), the
    contacts ("predicted"), or both; None where nothing carried it all (``stance_on_plates``, an older name, is True
    for a predicted stance too). The c3d.org trial's right cycle and first left one are on the plates; its second
    left one runs into the frames whose pelvis has no markers."""
    from tlem.io.trial import Cycle
    from tlem.pipeline.gait_summary import stance_reactions

    cycles = sample03_auto.summary["trial"]["cycles"]
    assert [c["stance_reactions"] for c in cycles["r"]] == ["measured"]
    assert [c["stance_reactions"] for c in cycles["l"]] == ["measured", None]
    time = np.linspace(0.0, 1.0, 11)
    cycle = Cycle(side="right", start=0.1, end=0.9, foot_off=0.5, source="file", stance_on_plates=True)
    predicted = np.zeros(11, bool)
    assert stance_reactions(cycle, time, None) == stance_reactions(cycle, time, predicted) == "measured"
    predicted[3] = True
    assert stance_reactions(cycle, time, predicted) == "measured and predicted"
    predicted[1:6] = True
    assert stance_reactions(cycle, time, predicted) == "predicted"


def test_the_run_says_what_the_scaling_chose(sample03_auto):
    """docs/guide/own_trial.md: a run prints what it chose (the marker set, the stature, the static frames) and
    summary.json records it; the stature's source was recorded only in a note's words."""
    from tlem.commands.run import subject_words

    scaling = sample03_auto.summary["scaling"]
    assert scaling["height_source"].startswith("estimated from (femur + tibia length)")
    words = subject_words(scaling)
    assert words.startswith("scaled with marker set helen-hayes (best match of the shipped sets")
    assert (
        f"stature {scaling['height_m']:.2f} m (estimated from" in words
        and "static frames: the first 10 frames" in words
    )


def test_unmeasured_frames_reach_one_filter_period_around_a_lost_segment(monkeypatch):
    """unmeasured_frames widens the frames a segment lacks markers in by the filter period on both sides, as the
    distance to the nearest such frame (it had built an n x n matrix of distances: 10 GB for a 10-minute walk)."""
    from types import SimpleNamespace

    import tlem.pipeline.motion as motion_module

    time = np.arange(0.0, 10.0, 0.01)
    lost = np.zeros(time.size, bool)
    lost[[300, 301, 700]] = True
    monkeypatch.setattr(motion_module, "poorly_measured_frames", lambda m: {"r": lost, "l": np.zeros_like(lost)})
    got = motion_module.unmeasured_frames(SimpleNamespace(time=time), 0.1)
    nearest = np.min(np.abs(time[:, None] - time[lost][None, :]), axis=1)  # the direct definition, on 1,000 frames
    np.testing.assert_array_equal(got, nearest <= 0.1 + 1e-9)
    assert got[290] and got[311] and not got[289] and not got[312] and got.sum() == 22 + 21
    assert not motion_module.unmeasured_frames(SimpleNamespace(time=time), 0.0)[299]
