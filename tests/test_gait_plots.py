"""The gait run's plots and the EMG comparison on the IST trial (c3d.org sample 00: eight EMG channels)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from tlem.output.gait_plots import group_activations, group_forces
from tlem.output.inverse_kinematics import worst_marker
from tlem.output.moment_arms import line_style

IST = "data/gait/c3dorg-ist-emg"


def test_group_sums_equal_the_element_sums():
    rng = np.random.default_rng(0)
    forces = pd.DataFrame(rng.uniform(0, 100, (5, 6)), columns=[f"e{k}" for k in range(6)])
    groups = ["gluteus_medius", "gluteus_medius", "soleus", "gluteus_medius", "soleus", "soleus"]
    sides = ["r", "r", "r", "l", "l", "l"]
    summed = group_forces(forces, groups, sides)
    assert set(summed.columns) == {"gluteus_medius_r", "soleus_r", "gluteus_medius_l", "soleus_l"}
    np.testing.assert_allclose(summed["gluteus_medius_r"], forces["e0"] + forces["e1"])
    np.testing.assert_allclose(summed["soleus_l"], forces["e4"] + forces["e5"])
    np.testing.assert_allclose(summed.to_numpy().sum(axis=1), forces.to_numpy().sum(axis=1))
    pcsa = np.array([1.0, 3.0, 1.0, 2.0, 1.0, 1.0])
    mean = group_activations(forces / 100, groups, sides, pcsa)
    np.testing.assert_allclose(mean["gluteus_medius_r"], (forces["e0"] + 3 * forces["e1"]) / 400)
    np.testing.assert_allclose(mean["gluteus_medius_l"], forces["e3"] / 100)


@pytest.fixture(scope="module")
def ist_run(shared_dir, tmp_path_factory):
    from tlem.output.gait import write_results
    from tlem.pipeline.gait import run_gait

    folder = shared_dir / IST
    if not (folder / "gait-emg.c3d").exists():
        pytest.skip("the IST trial is not in ../shared")
    # the files carry no mass (SOURCES.md); 62.6 kg is the static trial's median vertical plate force / g
    # grf="plates": the plates alone (the default, auto, predicts where the walk runs off them; tests/test_grf_auto.py)
    results = run_gait(folder / "gait-emg.c3d", static=folder / "static.c3d", mass=62.6, grf="plates", progress=False)
    out = write_results(results, tmp_path_factory.mktemp("ist") / "run")
    return results, out


def test_plots_and_emg_files_are_written(ist_run):
    _, out = ist_run
    for name in (
        "angles_moments.png",
        "contact_forces.png",
        "muscle_forces.png",
        "muscle_activations.png",
        "muscle_elements.png",
        "emg.png",
    ):
        assert (out / name).stat().st_size > 20_000, name
    header = (out / "emg.sto").read_text().split("endheader")[0]
    assert "measured" in header and "modelled" in header and "thesis ch. 5.2" in header
    # summary.json lists every figure drawn, emg.png among them (it had been listed before it was drawn)
    assert "emg.png" in json.loads((out / "summary.json").read_text())["plots"]["files"]


def test_the_summary_plots_are_the_two_they_say(ist_run, tmp_path):
    """--plots summary draws angles_moments.png and contact_forces.png only (plotting.PLOTS), an EMG run's emg.png
    not among them; its emg.sto is written in every case."""
    from tlem.output.gait import write_results

    results, _ = ist_run
    out = write_results(results, tmp_path / "summary", plots="summary")
    assert sorted(p.name for p in out.glob("*.png")) == ["angles_moments.png", "contact_forces.png"]
    assert json.loads((out / "summary.json").read_text())["plots"]["files"] == sorted(p.name for p in out.glob("*.png"))
    assert (out / "emg.sto").is_file()


def test_emg_channels_of_the_ist_trial_are_mapped_and_compared(ist_run):
    results, out = ist_run
    summary = json.loads((out / "summary.json").read_text())["emg"]
    mapped = {c["channel"]: c["muscle"] for c in summary["channels"]}
    assert mapped == {
        "RVAS": "vastus_lateralis_r",
        "RLAT": "biceps_femoris_r",
        "RGAS": "gastrocnemius_r",
        "RTIB": "tibialis_anterior_r",
        "LVAS": "vastus_lateralis_l",
        "LLAT": "biceps_femoris_l",
        "LGAS": "gastrocnemius_l",
        "LTIB": "tibialis_anterior_l",
    }
    assert summary["settings"]["highpass"] == {"cutoff_hz": 20.0, "order": 3, "type": "Butterworth"}
    # one complete cycle per side lies in the frames, from the plates' foot strike (left 0.494 s, right
    # 1.038 s: the stances in SOURCES.md's plate data) to the next (markers)
    strikes = {"r": 1.038, "l": 0.494}
    emg_time = results.emg.time
    channels = [ch.channel for ch in results.emg.channels]
    for c in summary["channels"]:
        assert len(c["cycles"]) == 1, c["channel"]
        cycle = c["cycles"][0]
        assert cycle["start_s"] == pytest.approx(strikes[c["muscle"][-1]], abs=0.002)
        # the correlation is Pearson's of the cycle's measured envelope and modelled curve, recomputed here
        j = channels.index(c["channel"])
        inside = (emg_time >= cycle["start_s"]) & (emg_time <= cycle["end_s"])
        r = np.corrcoef(results.emg.envelope[inside, j], results.emg.neural_input[inside, j])[0, 1]
        assert cycle["correlation"] == pytest.approx(r, abs=1e-12)
    # the gastrocnemii fire in late stance in the EMG and in the model (a plantar flexor's push-off): the measured
    # envelope agrees better with its own side's modelled curve than with that curve shifted by half a cycle or with
    # the other side's (both recomputed here), and positively
    for c in (c for c in summary["channels"] if "GAS" in c["channel"]):
        cycle = c["cycles"][0]
        j = channels.index(c["channel"])
        other = channels.index(("L" if c["channel"][0] == "R" else "R") + c["channel"][1:])
        inside = np.flatnonzero((emg_time >= cycle["start_s"]) & (emg_time <= cycle["end_s"]))
        measured, own = results.emg.envelope[inside, j], results.emg.neural_input[inside, j]
        shifted = np.roll(own, inside.size // 2)
        swapped = results.emg.neural_input[inside, other]
        assert cycle["correlation"] > 0.0, c["channel"]
        for wrong in (shifted, swapped):
            assert cycle["correlation"] > np.corrcoef(measured, wrong)[0, 1], c["channel"]
    # the modelled curve is the PCSA-weighted neural input of the muscle's elements
    mu = results.model.muscles
    j = [c.channel for c in results.emg.channels].index("RGAS")
    idx = mu.select("gastrocnemius_r")
    pcsa = mu.hill_parameters().pcsa[idx]
    curve = results.neural_input.to_numpy()[:, idx] @ (pcsa / pcsa.sum())
    np.testing.assert_allclose(results.emg.neural_input[:, j], curve / curve.max(), atol=1e-12)


def test_moment_arm_lines_do_not_repeat_within_forty_elements():
    styles = {tuple(sorted(line_style(k).items())) for k in range(40)}
    assert len(styles) == 40


def test_ik_plot_names_the_worst_marker():
    residuals = np.array([[0.001, np.nan, 0.002], [0.004, 0.031, np.nan]])
    result = SimpleNamespace(residuals=residuals, marker_names=("RASI", "RKNE", "RTOE"))
    assert worst_marker(result) == ("RKNE", 1, 0.031)
    assert worst_marker(SimpleNamespace(residuals=np.full((2, 3), np.nan), marker_names=("a", "b", "c"))) is None


def test_group_sums_of_the_run_equal_its_element_sums(ist_run):
    from tlem.output.gait_plots import element_groups

    results, _ = ist_run
    summed = group_forces(results.muscle_forces, *element_groups(results))
    forces = results.muscle_forces.to_numpy()
    for muscle in ("gluteus_medius_r", "gastrocnemius_l", "vastus_lateralis_r"):
        idx = results.model.muscles.select(muscle)
        np.testing.assert_allclose(summed[muscle].to_numpy(), forces[:, idx].sum(axis=1))
    np.testing.assert_allclose(summed.to_numpy().sum(axis=1), forces.sum(axis=1))


def test_groups_read_from_the_element_names_match_the_models_tags(ist_run):
    from tlem.output.gait_plots import element_groups

    results, _ = ist_run
    tags = results.model.muscles.mmodel.tags
    without_model = SimpleNamespace(model=None, muscle_forces=results.muscle_forces)
    assert element_groups(without_model) == (list(tags["group"]), list(tags["side"]))


def test_the_muscle_ranking_over_each_sides_cycle(ist_run, tmp_path):
    """Top muscles per joint (issue 21): over the side's cycle shown in the plots, in the order of the mean |moment|
    they carry; the stance plantarflexion moment, the largest of the ankle's, only the triceps surae can
    carry in full, and the stance hip abduction moment is gluteus medius's. The run ranks (results.summary has it,
    no plot needed); the plot draws the ranked muscles' moments, which sum to the mean |moment| the ranking lists."""
    from tlem.analyses.muscle_ranking import rank_run
    from tlem.output.gait_plots import element_groups, muscle_ranking

    results, out = ist_run
    ranking = results.summary["muscle_ranking"]
    assert ranking == results.muscle_ranking.summary == json.loads((out / "summary.json").read_text())["muscle_ranking"]
    assert ranking["top"] == 6
    top4 = rank_run(
        results.model, results.q, results.muscle_forces, *element_groups(results), results.shown_cycles, top=4
    ).summary
    for side in "rl":
        view = results.shown_cycles[side]
        assert ranking["cycles"][side] == ([view.cycle["start_s"], view.cycle["end_s"]] if view.cycle else None)
        for coordinate, entries in ranking["sides"][side].items():
            means = [e["mean_abs_moment_Nm"] for e in entries]
            assert len(entries) == 6 and means == sorted(means, reverse=True), coordinate
            assert 0 < sum(e["share"] for e in entries) <= 1 + 1e-9
            assert top4["sides"][side][coordinate] == entries[:4]  # the top 4 are the first 4 of the top 6
            curves = results.muscle_ranking.moments[side][coordinate]
            np.testing.assert_allclose(np.abs(curves[view.mask]).mean(axis=0), means, atol=5e-4)  # rounded to 1e-3
        assert ranking["sides"][side]["ankle_angle"][0]["muscle"] in ("soleus", "gastrocnemius")
        assert ranking["sides"][side]["hip_adduction"][0]["muscle"] == "gluteus_medius"
    muscle_ranking(results, tmp_path / "ranking.png")
    assert (tmp_path / "ranking.png").stat().st_size > 20_000


def test_the_ist_run_carries_its_verdict(ist_run):
    # the IST walk: reserves in most frames, a residual above body weight, half the frames off the plates
    # (docs/validation/in_vivo_loads.md): every leg and joint is flagged, and the plots' titles say so
    from tlem.output.gait_plots import verdict_line

    results, _ = ist_run
    verdict = results.summary["verdict"]
    assert not verdict["physiological"]
    assert sorted(verdict["not_physiological"]) == ["left hip", "left knee", "right hip", "right knee"]
    assert any("off the plates" in w for w in verdict["why"]) and any("cannot balance" in w for w in verdict["why"])
    assert verdict_line(results).startswith("NOT PHYSIOLOGICAL for this trial")


@pytest.mark.single_thread
def test_plots_drawn_aside_are_the_plots_drawn_here(tmp_path):
    """write_plots with the muscle pages in a second process writes the same files, byte for byte, as drawing them
    all in this one; its activations page (drawn into the forces' figure) is the figure
    drawn anew (subject01, 0.9-1.4 s)."""
    import hashlib

    from tlem.commands.demo import demo_trial
    from tlem.output.gait_plots import element_groups, muscle_activations, write_plots
    from tlem.output.plotting import can_draw_aside
    from tlem.pipeline.gait import run_gait

    results = run_gait(**demo_trial(), time_range=(0.9, 1.4), progress=False)
    here, aside = tmp_path / "here", tmp_path / "aside"
    here.mkdir(), aside.mkdir()
    write_plots(results, here, aside=False)
    # the activations drawn into the forces' figure (write_plots) are the figure muscle_activations draws anew
    alone = tmp_path / "alone.png"
    groups, sides = element_groups(results)
    muscle_activations(results, alone, groups, sides, results.model.muscles.hill_parameters().pcsa)
    assert alone.read_bytes() == (here / "muscle_activations.png").read_bytes()
    # drawn in a second process: the same files (only where there is one; otherwise aside=True draws here too)
    if not can_draw_aside():
        pytest.skip("no second process here (one CPU, threads, or not Linux): the aside comparison is not made")
    write_plots(results, aside, aside=True)
    names = sorted(p.name for p in here.glob("*.png"))
    assert names == sorted(p.name for p in aside.glob("*.png")) and "muscle_activations.png" in names
    for name in names:
        assert (
            hashlib.sha256((here / name).read_bytes()).digest() == hashlib.sha256((aside / name).read_bytes()).digest()
        ), name


@pytest.mark.single_thread
def test_a_failed_drawing_process_is_drawn_here_and_an_interrupted_one_stopped(tmp_path):
    import os
    import time

    from tlem.output.plotting import can_draw_aside, drawn_aside

    if not can_draw_aside():
        pytest.skip("no second process here (one CPU, threads, or not Linux)")
    me = os.getpid()
    drawn = []

    def fails_aside():  # fails in the second process; drawn here it succeeds
        if os.getpid() != me:
            raise RuntimeError("no fonts")
        drawn.append(os.getpid())

    with drawn_aside(fails_aside):
        pass
    assert drawn == [me]

    marker = tmp_path / "late"

    def slow():
        time.sleep(5)
        marker.write_text("drawn")

    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt), drawn_aside(slow):
        raise KeyboardInterrupt
    time.sleep(0.2)
    assert time.monotonic() - started < 4 and not marker.exists()
