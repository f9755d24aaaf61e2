"""The verdict of a gait run (tlem.stages.plausibility.verdict; issue 28, item 3): limits from the in vivo
references, per leg and joint, and where it is shown (terminal, plots)."""

from __future__ import annotations

import numpy as np
import pytest

from tlem.analyses.in_vivo_loads import ORTHOLOAD_2016_LEVEL_WALKING
from tlem.stages.plausibility import verdict, verdict_limits


def _orthoload() -> tuple[float, float]:
    """Mean and SD (ddof 1) of OrthoLoad's 10 patients' peak resultants, computed here from the vectors."""
    peaks = [np.linalg.norm(f) for _, f in ORTHOLOAD_2016_LEVEL_WALKING.values()]
    return float(np.mean(peaks)), float(np.std(peaks, ddof=1))


def test_the_limits_are_the_highest_in_vivo_mean_plus_three_sd():
    mean, sd = _orthoload()
    limits = verdict_limits()
    assert limits["hip"]["limit_bw"] == pytest.approx(mean + 3 * sd)  # 247 + 3 x 20
    assert limits["hip"]["limit_bw"] == pytest.approx(308.0, abs=0.5)
    # the knee: Kutzner 2010's 261 %BW with the hip patients' relative SD
    assert limits["knee"]["limit_bw"] == pytest.approx(261.0 * (1 + 3 * sd / mean))
    assert limits["knee"]["reference"] == "Kutzner 2010"


def _peaks(hip_r=250.0, hip_l=250.0, knee_r=250.0, knee_l=250.0) -> dict:
    return {"hip_r": [hip_r], "hip_l": [hip_l], "knee_r": [knee_r], "knee_l": [knee_l]}


def _verdict(peaks, reserve=None, infeasible=None, residual=0.3, unsupported=0, frames=100):
    return verdict(
        peaks,
        frames,
        reserve or {"r": 0, "l": 0},
        infeasible or {"r": 0, "l": 0},
        residual_force_bw=residual,
        unsupported_frames=unsupported,
    )


def test_a_peak_above_the_limit_flags_that_leg_and_joint_only():
    hip = verdict_limits()["hip"]["limit_bw"]
    v = _verdict(_peaks(hip_l=hip + 1.0, hip_r=hip - 1.0))
    assert not v["physiological"]
    assert v["not_physiological"] == ["left hip"]
    assert v["legs"]["r"]["hip"]["physiological"] and v["legs"]["l"]["knee"]["physiological"]
    assert "NOT physiological" in v["lines"][0] and "right leg: within the limits" in v["lines"][1]
    assert "left hip" in v["title"]
    ok = _verdict(_peaks(hip_l=hip - 1.0))
    assert ok["physiological"] and ok["title"] == "" and "no sign" in ok["lines"][0]


def test_reserves_in_more_than_a_quarter_of_a_legs_frames_flag_its_joints():
    at = _verdict(_peaks(), reserve={"r": 25, "l": 0})  # exactly a quarter: not more
    assert at["physiological"]
    over = _verdict(_peaks(), reserve={"r": 26, "l": 3}, infeasible={"r": 20, "l": 0}, residual=1.3, unsupported=40)
    assert over["not_physiological"] == ["right hip", "right knee"]
    text = "\n".join(over["lines"])
    assert "reserves in 26 of 100 frames" in text
    # why: the frames the muscles cannot balance, the residual above body weight, the frames off the plates
    assert "cannot balance" in text and "1.3 body weight" in text and "40 of 100 frames off the plates" in text


def test_a_side_without_complete_cycles_is_judged_on_its_stances_and_said_so():
    hip = verdict_limits()["hip"]["limit_bw"]
    v = verdict(
        {"hip_r": [hip + 50.0], "hip_l": [], "knee_r": [], "knee_l": []},
        50,
        {"r": 0, "l": 0},
        {"r": 0, "l": 0},
        residual_force_bw=0.2,
        unsupported_frames=0,
        peak_kind={"hip_r": "per complete stance; no complete cycle"},
    )
    assert "per complete stance; no complete cycle" in v["legs"]["r"]["hip"]["reasons"][0]
    assert v["legs"]["l"]["hip"]["stance_peak_bw"] is None and v["legs"]["l"]["hip"]["physiological"]


class _Results:
    def __init__(self, summary):
        self.summary = summary


def test_the_plots_and_the_terminal_carry_it(capsys, tmp_path):
    from tlem.commands.run import print_summary
    from tlem.output.gait_plots import verdict_line

    hip = verdict_limits()["hip"]["limit_bw"]
    v = _verdict(_peaks(hip_r=hip + 80.0))
    assert verdict_line(_Results({"verdict": v})).startswith("NOT PHYSIOLOGICAL for this trial: right hip")
    assert verdict_line(_Results({"verdict": _verdict(_peaks())})) == ""
    timing = {"total": {"seconds": 1.0, "frames": 100, "frames_per_second": 100.0}}
    summary = {
        "timing": timing,
        "trial": {"frames": 100, "start_s": 0.0, "end_s": 1.0},
        "settings": {"criterion": "energy", "bounds": "ifdo"},
        "inputs": {"mass_kg": 70.0, "mass": {"source": "given"}},
        "reserves": {"frames_with_reserve_over_1Nm": 0},
        "equilibrium_check_max_Nm": 1e-7,
        "warnings": ["something"],
        "verdict": v,
        "peak_contact_force_bw": {k: vals for k, vals in _peaks(hip_r=hip + 80.0).items()},
        "peak_contact_force_bw_per_stance": {},
    }
    print_summary(_Results(summary), tmp_path)
    lines = capsys.readouterr().out.splitlines()
    at = next(i for i, line in enumerate(lines) if "verdict:" in line)
    peaks = [i for i, line in enumerate(lines) if line.strip().startswith("peak ")]
    assert lines[at].strip().startswith("verdict: the loads are NOT physiological")
    assert all(i > at for i in peaks)  # the verdict before the peaks
    assert at > next(i for i, line in enumerate(lines) if "warning:" in line)  # after the warnings
    hip_line = next(line for line in lines if "peak hip_r" in line)
    assert "not physiological" in hip_line and "per complete gait cycle on the plates" in hip_line
    assert "not physiological" not in next(line for line in lines if "peak knee_r" in line)


def test_the_view_hint_can_be_pasted_as_it_is(capsys, tmp_path):
    """The last line's hint quotes a results folder with spaces (``tlem view 'my trials/run 1'``), so that it works
    pasted into a shell, as the README says the hints do."""
    import shlex

    from tlem.commands.run import print_summary

    summary = {
        "timing": {"total": {"seconds": 1.0, "frames": 100, "frames_per_second": 100.0}},
        "trial": {"frames": 100, "start_s": 0.0, "end_s": 1.0},
        "settings": {"criterion": "energy", "bounds": "ifdo"},
        "inputs": {"mass_kg": 70.0, "mass": {"source": "given"}},
        "reserves": {"frames_with_reserve_over_1Nm": 0},
        "equilibrium_check_max_Nm": 1e-7,
        "warnings": [],
        "verdict": _verdict(_peaks()),
        "peak_contact_force_bw": _peaks(),
        "peak_contact_force_bw_per_stance": {},
    }
    out = tmp_path / "my trials" / "Søren's run 1"
    print_summary(_Results(summary), out)
    last = capsys.readouterr().out.splitlines()[-1]
    assert shlex.split(last.split("look at it with: ", 1)[1])[1:] == ["view", str(out)]


def test_a_stance_the_time_window_cuts_is_not_complete():
    """subject01's left stance runs 1.25-2.02 s: in a run of 0.6-1.6 s it is cut by the window, so the verdict may not
    judge it as a complete stance (it had: 293 %BW of its first half, "no sign", where the whole stance gives 419 %BW,
    "NOT physiological: left hip"). A stance inside the window stays complete."""
    from importlib import resources
    from pathlib import Path

    from tlem.pipeline.gait import run_gait

    s01 = Path(str(resources.files("tlem") / "data" / "examples" / "opensim-subject01"))
    r = run_gait(
        s01 / "subject01_walk1.trc", static=s01 / "subject01_static.trc", mass=72.6, height=1.80,
        time_range=(0.6, 1.6), progress=False,
    )  # fmt: skip
    stances = (
        r.summary["peak_contact_force_bw_per_stance"]["hip_l"] + r.summary["peak_contact_force_bw_per_stance"]["hip_r"]
    )
    assert any(s["end_s"] > 1.6 for s in stances) and any(s["complete"] for s in stances)
    for s in stances:
        assert s["complete"] == (s["start_s"] >= 0.6 - 0.01 and s["end_s"] <= 1.6 + 0.01), s
