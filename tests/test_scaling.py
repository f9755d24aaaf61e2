"""Scaling: known factors are re-estimated from synthetic static trials; geometry and muscle
parameters scale as the thesis says; the scaled model folder round-trips through load_model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tlem
from tlem.errors import TlemError
from tlem.io.trial import Markers, Trial
from tlem.model.build import build_model
from tlem.model.dataset import load_dataset
from tlem.model.load import read_scaled_model as load_scaled
from tlem.model.markersets import landmark_point, load_markerset, match_markerset
from tlem.model.meshes import body_meshes
from tlem.model.scaling import element_lengths, harrington_hip_centre, plantar_normal, scale_dataset
from tlem.output.calibration import save_scaled
from tlem.stages.calibration import flat_feet, scale_model

EXAMPLES = Path(tlem.__file__).parent / "data" / "examples"


def truth_factors(width: float, femur: float, tibia: float, foot: float) -> tuple[dict, np.ndarray]:
    """Factors of a synthetic subject under the rules that markers can observe (module doc of
    tlem.model.scaling): pelvis x = z = width factor when the posterior marker is a sacral one, pelvis y
    from the Harrington ratio, hat the geometric mean; hip centre from the regression."""
    ds = load_dataset()
    pw_m = 2 * ds.landmarks["pelvis"]["right_anterior_superior_iliac_spine"][2]
    pd_m = -ds.landmarks["pelvis"]["right_posterior_superior_iliac_spine"][0]
    pw, pd = width * pw_m, width * pd_m
    sy = (0.30 * pw * 1000 + 10.9) / (0.30 * pw_m * 1000 + 10.9)
    pelvis = np.array([width, sy, width])
    f = {
        "pelvis": pelvis,
        "hat": np.full(3, np.prod(pelvis) ** (1 / 3)),
        "femur": np.full(3, femur),
        "patella": np.full(3, femur),
        "tibia": np.full(3, tibia),
        "talus": np.full(3, foot),
        "foot": np.full(3, foot),
    }
    return f, harrington_hip_centre(pw, pd)


def synthetic_static(markerset_name: str, factors: dict, hip: np.ndarray, rng, frames: int = 5) -> Trial:
    """A static trial (model frame) of a model scaled by ``factors``: neutral joints, a random pelvis
    pose; landmark markers on the scaled landmarks, cluster markers at random body points."""
    ms = load_markerset(markerset_name)
    ds = scale_dataset(load_dataset(), factors, hip_centre=hip)
    model = build_model(70.0, 1.75, ds)
    data = model.pin_model.createData()
    q = model.neutral_configuration()
    q[:3] = [0.3, q[1], -0.2]
    q[3:7] = pin.Quaternion(pin.exp3(np.array([0.0, 0.7, 0.0]))).coeffs()  # facing another way
    pin.framesForwardKinematics(model.pin_model, data, q)
    names = [n for n, s in ms.markers.items() if s.alias_of is None]  # each marker once, by its first name
    local = {
        n: (
            landmark_point(ds, ms.markers[n])
            if not ms.markers[n].is_cluster
            else rng.uniform(-0.05, 0.05, 3) + [0, 0.15, 0]
        )
        for n in names
    }
    world = np.array([data.oMf[model.pin_model.getFrameId(ms.markers[n].body)].act(local[n]) for n in names])
    pos = np.repeat(world[None], frames, axis=0)
    names.append("NOT_IN_SET")
    pos = np.concatenate([pos, np.zeros((frames, 1, 3))], axis=1)
    return Trial(
        sources=(Path(f"synthetic-{markerset_name}.trc"),),
        frame="model",
        markers=Markers(tuple(names), np.arange(frames) / 100.0, pos),
    )


@pytest.mark.parametrize("markerset", ["gait2392", "helen-hayes", "cleveland"])
def test_known_factors_are_recovered(markerset):
    rng = np.random.default_rng(10)
    factors, hip = truth_factors(width=1.08, femur=1.21, tibia=1.13, foot=0.94)
    trial = synthetic_static(markerset, factors, hip, rng)
    scaled = scale_model(trial, 70.0, 1.75, markerset)
    # The subject's hip centre comes from the regression in the marker pelvis frame (ASIS and mid-PSIS
    # plane); the TLEM 2.0 PSIS lie 0.3 mm below the ASIS plane, a 0.14° tilt of that frame, which
    # moves the hip centre by 0.2 mm: hence 5e-4 and not round-off on the leg factors.
    for seg, f in factors.items():
        tol = 1e-9 if seg in ("pelvis", "hat") else 5e-4
        np.testing.assert_allclose(scaled.estimate.factors[seg], f, rtol=tol, err_msg=seg)
    np.testing.assert_allclose(scaled.estimate.hip_centre, hip, atol=1e-6)  # PD: 0.3 mm PSIS drop, as above
    assert scaled.report["static_residual_landmarks_rms_mm"] < 0.5
    assert scaled.report["markers_unknown"] == ["NOT_IN_SET"]
    # the cluster markers are registered where they were put
    assert scaled.report["static_residual_all_rms_mm"] < 0.5


def test_harrington_regression_on_the_tlem_pelvis():
    # Harrington et al. 2007: x = -0.24 PD - 9.9, y = -0.30 PW - 10.9, z = 0.33 PW + 7.3 (mm)
    hip = 1000 * harrington_hip_centre(0.2354, 0.1232)
    np.testing.assert_allclose(hip, [-0.24 * 123.2 - 9.9, -0.30 * 235.4 - 10.9, 0.33 * 235.4 + 7.3])
    assert harrington_hip_centre(0.2354, 0.1232, "l")[2] == pytest.approx(-hip[2] / 1000)
    # and it is within 6 mm of the specimen's own hip centre (Table A6)
    own = 1000 * load_dataset().joints["hip"].centre["pelvis"]
    assert np.max(np.abs(hip - own)) < 6.0


def test_uniform_scaling_scales_geometry_and_muscle_parameters():
    ds = load_dataset()
    k, mass_ratio = 1.3, 0.8
    scaled = scale_dataset(
        ds,
        {s: np.full(3, k) for s in ("pelvis", "hat", "femur", "patella", "tibia", "talus", "foot")},
        mass_ratio=mass_ratio,
    )
    np.testing.assert_allclose(element_lengths(scaled), k * element_lengths(ds), rtol=1e-12)
    for a, b in zip(ds.elements, scaled.elements, strict=False):
        assert b.fibre_length == pytest.approx(k * a.fibre_length)
        assert b.tendon_slack_length == pytest.approx(k * a.tendon_slack_length)
        assert b.mass == pytest.approx(mass_ratio * a.mass)
        assert b.pcsa == pytest.approx(a.pcsa * mass_ratio / k)
        assert b.pennation == a.pennation
        for p, q in zip(a.points, b.points, strict=False):
            np.testing.assert_allclose(q.position, k * p.position)
    for name, c in ds.cylinders.items():
        assert scaled.cylinders[name].radius == pytest.approx(k * c.radius)
        np.testing.assert_allclose(scaled.cylinders[name].axis, c.axis)
    np.testing.assert_allclose(scaled.joints["knee"].centre["tibia"], k * ds.joints["knee"].centre["tibia"])
    np.testing.assert_allclose(
        scaled.landmarks["femur"]["lateral_epicondyle"], k * ds.landmarks["femur"]["lateral_epicondyle"]
    )
    mesh, generic = body_meshes(scaled, "femur_l")[0], body_meshes(ds, "femur_l")[0]
    np.testing.assert_allclose(mesh.vertices, k * generic.vertices)


def test_anisotropic_pelvis_changes_only_pelvis_points():
    ds = load_dataset()
    f = np.array([1.2, 0.9, 1.1])
    scaled = scale_dataset(ds, {"pelvis": f})
    for a, b in zip(ds.elements, scaled.elements, strict=False):
        for p, q in zip(a.points, b.points, strict=False):
            np.testing.assert_allclose(q.position, (f if p.segment == "pelvis" else 1.0) * p.position)
    gm = scaled.cylinders["gluteus_maximus"]
    a = ds.cylinders["gluteus_maximus"].axis * f
    np.testing.assert_allclose(gm.axis, a / np.linalg.norm(a))
    assert np.linalg.norm(gm.axis) == pytest.approx(1.0)


def test_bad_factors_are_rejected():
    with pytest.raises(TlemError, match="unknown segment"):
        scale_dataset(load_dataset(), {"arm": np.ones(3)})
    with pytest.raises(TlemError, match="between"):
        scale_dataset(load_dataset(), {"femur": np.array([1.0, -1.0, 1.0])})


def test_scaled_model_folder_round_trips(tmp_path):
    rng = np.random.default_rng(11)
    factors, hip = truth_factors(width=1.05, femur=1.1, tibia=1.15, foot=1.0)
    scaled = scale_model(synthetic_static("gait2392", factors, hip, rng), 81.0, 1.83, "gait2392")
    out = save_scaled(scaled, tmp_path / "subject")
    assert {"model.json", "model.urdf", "report.md", "report.json", "static_residuals.csv"} <= {
        p.name for p in out.iterdir()
    }
    assert (out / "meshes" / "femur_l.obj").exists()
    loaded = tlem.load_model(out)
    assert loaded.mass == 81.0 and loaded.height == 1.83
    for a, b in zip(scaled.model.pin_model.jointPlacements, loaded.pin_model.jointPlacements, strict=False):
        np.testing.assert_allclose(a.translation, b.translation, atol=1e-12)
    for a, b in zip(scaled.model.pin_model.inertias, loaded.pin_model.inertias, strict=False):
        assert a.mass == pytest.approx(b.mass)
    assert set(loaded.marker_placement.names) == set(scaled.placement.names)
    assert loaded.muscles is not None
    # rewriting replaces the folder
    save_scaled(scaled, out)
    assert load_scaled(out).mass == 81.0
    with pytest.raises(TlemError, match="made for mass"):
        tlem.load_model(out, mass=70.0)
    with pytest.raises(TlemError, match="no model.json"):
        tlem.load_model(tmp_path)


def test_markerset_files_and_matching(tmp_path):
    ms, scores = match_markerset(["RASI", "LASI", "SACR", "RKNE", "RANK", "XYZ"])
    assert ms.name == "helen-hayes" and scores["gait2392"] == 0
    ms, _ = match_markerset(["R.ASIS", "L.ASIS", "V.Sacral", "R.Heel"])
    assert ms.name == "gait2392"
    with pytest.raises(TlemError, match="no shipped marker set"):
        match_markerset(["A", "B"])
    bad = tmp_path / "bad.toml"
    bad.write_text('[markers.X]\nbody = "femur_r"\nlandmark = "nose"\n')
    with pytest.raises(TlemError, match="no landmark 'nose'"):
        load_markerset(bad)
    bad.write_text('[markers.X]\nbody = "arm"\n')
    with pytest.raises(TlemError, match="body 'arm'"):
        load_markerset(bad)
    bad.write_text("[markers.X\n")
    with pytest.raises(TlemError, match="not a valid TOML"):
        load_markerset(bad)
    good = tmp_path / "lab.toml"
    good.write_text(
        '[markerset]\nname = "lab"\n[markers.KNEE]\nbody = "femur_l"\nlandmark = "lateral_epicondyle"\n'
        "offset = [0.0, 0.0, 0.01]\nweight = 3\n"
    )
    lab = load_markerset(good)
    p = landmark_point(load_dataset(), lab.markers["KNEE"])
    lat = load_dataset().landmarks["femur"]["lateral_epicondyle"]
    np.testing.assert_allclose(p, np.diag([1, 1, -1]) @ (lat + [0, 0, 0.01]))  # mirrored for the left
    assert lab.markers["KNEE"].weight == 3


def test_scaling_needs_pelvis_markers():
    trial = Trial(
        sources=(Path("x.trc"),),
        frame="model",
        markers=Markers(("RKNE", "RANK", "RTOE"), np.arange(3) / 100.0, np.zeros((3, 3, 3))),
    )
    with pytest.raises(TlemError, match="ASIS"):
        scale_model(trial, 70.0, 1.7, "helen-hayes")


def test_flat_feet_levels_the_sole_and_leaves_the_rest():
    model = tlem.load_model()
    rng = np.random.default_rng(12)
    q = np.repeat(model.neutral_configuration()[None], 4, axis=0)  # standing-like: joints within 15 deg
    q[:, 7:] += rng.uniform(-0.26, 0.26, (4, q.shape[1] - 7))
    q[:, 3:7] = [pin.Quaternion(pin.exp3(np.array([0.1, a, -0.05]))).coeffs() for a in rng.uniform(-3, 3, 4)]
    flat = flat_feet(model, q)
    data = model.pin_model.createData()
    n = plantar_normal(model.dataset)
    assert n[1] > 0.99  # the TLEM 2.0 plantar landmarks lie in a horizontal plane of the foot frame
    changed = [1 + model.coordinate_names.index(f"{c}_{s}") for c in ("ankle_angle", "subtalar_angle") for s in "rl"]
    keep = np.setdiff1d(np.arange(q.shape[1]), changed)
    np.testing.assert_array_equal(flat[:, keep], q[:, keep])
    for qf in flat:
        pin.framesForwardKinematics(model.pin_model, data, qf)
        for side, m in (("r", np.eye(3)), ("l", np.diag([1.0, 1.0, -1.0]))):
            up = data.oMf[model.pin_model.getFrameId(f"foot_{side}")].rotation @ (m @ n)
            np.testing.assert_allclose(up, [0.0, 1.0, 0.0], atol=1e-9)


def test_foot_flat_recovers_the_static_ankle_of_shod_markers():
    """Markers on a shoe sit above the landmarks they are mapped to. Raising the heel marker by 25 mm
    (a heel counter) tilts the foot of a plain marker fit; with the feet set flat, the standing
    subject's ankle and subtalar angles (0 in the synthetic trial) come back."""
    rng = np.random.default_rng(13)
    factors, hip = truth_factors(width=1.0, femur=1.1, tibia=1.1, foot=1.05)
    trial = synthetic_static("gait2392", factors, hip, rng)
    for name in ("R.Heel", "L.Heel"):
        trial.markers.positions[:, trial.markers.names.index(name), 1] += 0.025
    fitted = scale_model(trial, 70.0, 1.75, "gait2392", foot_flat=False).report
    flat = scale_model(trial, 70.0, 1.75, "gait2392").report  # a standing trial: foot_flat by default
    assert flat["foot_flat"] and not fitted["foot_flat"]
    assert abs(fitted["static_pose_deg"]["ankle_angle_r"]) > 2.0
    for c in ("ankle_angle_r", "ankle_angle_l", "subtalar_angle_r", "subtalar_angle_l"):
        assert abs(flat["static_pose_deg"][c]) < 0.5, c
    assert any("feet flat" in n for n in flat["notes"])


def test_tibial_torsion_is_measured_and_mirror_symmetric():
    from tlem.model.scaling import torsion_angle

    # right leg, y up, x forward, z lateral: the bimalleolar axis turned 20 deg external (lateral
    # malleolus backwards) about the vertical shank
    turn = np.radians(20.0)
    ankle_lat = np.array([-0.03 * np.sin(turn), 0.0, 0.03 * np.cos(turn)])
    assert torsion_angle(np.array([0, 0.4, 0.05]), np.array([0, 0.4, -0.05]), ankle_lat, -ankle_lat) == pytest.approx(
        20.0
    )
    # a synthetic subject built from the model itself has the model's torsion on both sides
    rng = np.random.default_rng(14)
    factors, hip = truth_factors(width=1.0, femur=1.2, tibia=1.1, foot=1.0)
    tt = scale_model(synthetic_static("gait2392", factors, hip, rng), 70.0, 1.75, "gait2392").report[
        "tibial_torsion_deg"
    ]
    # (0.01 deg: the model value is the generic specimen's; femur and tibia factors that differ move the
    # mid-epicondyle point relative to the malleoli a little)
    assert tt["r"] == pytest.approx(tt["l"], abs=1e-9)
    assert tt["r"] == pytest.approx(tt["model"], abs=0.01)
    assert 20.0 < tt["model"] < 40.0  # TLEM 2.0's specimen: 31.8 deg


def _blank(trial: Trial, names, frames=slice(None)) -> Trial:
    pos = trial.markers.positions.copy()
    for n in names:
        pos[frames, trial.markers.names.index(n)] = np.nan
    return Trial(sources=trial.sources, frame="model", markers=Markers(trial.markers.names, trial.markers.time, pos))


def test_static_trial_without_knee_or_heel_markers_is_a_clear_error():
    """Knee markers missing on one side and heel markers on both: the femur is measured on the other
    side, the foot from the ankle (this path crashed with UnboundLocalError); knee markers missing on
    both sides: one TlemError naming the file and the set's knee markers."""
    rng = np.random.default_rng(15)
    factors, hip = truth_factors(width=1.0, femur=1.1, tibia=1.05, foot=1.0)
    trial = synthetic_static("helen-hayes", factors, hip, rng)
    one_knee = _blank(trial, ["RKNE", "RKNM", "RMKNE", "RHEE", "LHEE"])
    scaled = scale_model(one_knee, 70.0, 1.75, "helen-hayes")
    notes = " ".join(scaled.report["notes"])
    assert "femur: measured on the left side only" in notes and "RKNE" in notes
    assert "no heel marker; foot length from lateral_malleolus + medial_malleolus" in notes
    np.testing.assert_allclose(scaled.estimate.factors["femur"], factors["femur"], rtol=5e-4)
    no_knees = _blank(trial, ["RKNE", "RKNM", "RMKNE", "LKNE", "LKNM", "LMKNE", "RHEE", "LHEE"])
    with pytest.raises(
        TlemError,
        match=r"synthetic-helen-hayes.trc: scaling cannot measure the femur on either "
        r"side: the static trial lacks a knee marker \(RKNE, LKNE, RKNM",
    ):
        scale_model(no_knees, 70.0, 1.75, "helen-hayes")


def test_static_frames_are_those_with_every_landmark_marker():
    """Frames where a knee marker is missing are not static frames (a standing trial uses the
    others); a moving trial uses the consecutive complete frames where the markers move least."""
    from tlem.stages.calibration import static_frames

    rng = np.random.default_rng(16)
    factors, hip = truth_factors(width=1.0, femur=1.1, tibia=1.05, foot=1.0)
    trial = synthetic_static("helen-hayes", factors, hip, rng, frames=12)
    gappy = _blank(trial, ["RKNE"], slice(0, 4))
    report = scale_model(gappy, 70.0, 1.75, "helen-hayes").report
    assert report["static_frames_used"] == 8 and "8 of 12 frames" in report["static_frames"]
    # a marker seen in 2 of the 12 frames does not decide them: it is named and not required
    flicker = _blank(trial, ["LKNE"], slice(2, 12))
    report = scale_model(flicker, 70.0, 1.75, "helen-hayes").report
    assert report["static_frames_used"] == 12 and any("without requiring LKNE" in n for n in report["notes"])
    # a moving trial: 30 frames, the markers still from frame 14 to 21 only, a marker missing in frame 16
    names = ["A", "B", "C"]
    time = np.arange(30) / 100.0
    pos = np.zeros((30, 3, 3))
    speed = np.where((np.arange(30) >= 15) & (np.arange(30) <= 21), 0.0, 0.01)
    pos[:, :, 0] = np.cumsum(speed)[:, None]
    pos[16, 1] = np.nan
    frames, how, _ = static_frames(pos, time, names, names, moving=True, window=4)
    np.testing.assert_array_equal(frames, [17, 18, 19, 20])  # the first still window without frame 16
    assert "0.170–0.200 s" in how
    frames, how, _ = static_frames(pos, time, names, names, moving=False)
    assert frames.size == 29 and 16 not in frames


def test_cleveland_names_variants_and_the_closest_set():
    """Cleveland-style labels match the cleveland set; variant spellings (R.TO, r_hee, VSAC) match
    helen-hayes by alias or normalised name; with no match the message names the closest set and the
    landmark markers it lacks."""
    ist = (
        "ROFF RASI LASI VSAC RPSI LPSI RGRT RTHI RLFC RTTB RSHA RLMA RPM1 RCAL RTOE LGRT LTHI LLFC LTTB LSHA "
        "LLMA LPM1 LCAL LTOE"
    ).split()
    ms, scores = match_markerset(ist)
    assert ms.name == "cleveland" and scores["cleveland"] == 23
    assert ms.markers["RGRT"].landmark == ("greater_trochanter",) and ms.markers["RCAL"].landmark == ("heel_contact",)
    assert ms.lacking(ist) == ["RMFC", "LMFC", "RMMA", "LMMA"]
    variants = ["R.TO", "L.TO", "r_hee", "L.HEE", "RASI", "LASI", "VSAC"]
    ms, _ = match_markerset(variants)
    assert ms.name == "helen-hayes"
    assert ms.lookup(variants) == {
        "R.TO": "RTO",
        "L.TO": "LTO",
        "r_hee": "RHEE",
        "L.HEE": "LHEE",
        "RASI": "RASI",
        "LASI": "LASI",
        "VSAC": "VSAC",
    }
    renamed = ms.for_trial(variants)
    assert renamed.markers["R.TO"].landmark == ("second_metatarsal_contact",) and "RTO" not in renamed.markers
    with pytest.raises(
        TlemError,
        match=r"walk.c3d: no shipped marker set .* the closest is 'cleveland' \(names in "
        r"common: RGRT, LGRT\), which lacks RASI, LASI, RPSI",
    ):
        match_markerset(["RGRT", "LGRT", "HEAD"], path="walk.c3d")


def test_cleveland_synthetic_static_scales_with_every_marker_used():
    rng = np.random.default_rng(17)
    factors, hip = truth_factors(width=1.02, femur=1.1, tibia=1.05, foot=0.97)
    scaled = scale_model(synthetic_static("cleveland", factors, hip, rng), 70.0, 1.75)  # set chosen by matching
    assert scaled.report["markerset"] == "cleveland" and scaled.report["markers_unknown"] == ["NOT_IN_SET"]


def test_a_frame_without_markers_is_skipped_without_numpy_noise():
    """A static trial whose first frame has no markers: scaled from the other frames, and no
    RuntimeWarning ("Mean of empty slice") on the way (the NaN is expected and handled)."""
    import warnings

    rng = np.random.default_rng(18)
    factors, hip = truth_factors(width=1.0, femur=1.1, tibia=1.05, foot=1.0)
    trial = synthetic_static("cleveland", factors, hip, rng, frames=6)
    empty = _blank(trial, trial.markers.names, slice(0, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        report = scale_model(empty, 70.0, 1.75).report
    assert report["static_frames_used"] == 5
    np.testing.assert_allclose(report["factors"]["femur"], factors["femur"], rtol=5e-4)


def test_a_file_that_is_no_model_says_so(tmp_path):
    """`tlem.load_model("static.trc")` said "cannot read the scaled model: Expecting value: line 1 column 1": a file
    of another kind given where a scaled model goes is now called that, whether text (a trial) or binary (a C3D)."""
    import tlem
    from tlem.errors import TlemError

    trc, c3d = tmp_path / "static.trc", tmp_path / "walk.c3d"
    trc.write_text("PathFileType\t4\t(X/Y/Z)\tstatic.trc\n")
    c3d.write_bytes(bytes([0x02, 0x50, 0xFF, 0xFE, 0x00, 0x9C]))
    for path, words in ((trc, "not JSON"), (c3d, "not text")):
        with pytest.raises(TlemError, match=f"not a scaled model .*: {words}"):
            tlem.load_model(path)
