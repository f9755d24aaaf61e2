"""The meshcat viewer: results interface, muscle paths (wrap arcs), static page, loopback server, CLI."""

import base64
import gzip
import re
import struct
import time
from pathlib import Path

import numpy as np
import pytest
import umsgpack
from helpers.viewer import default_model, synthetic_walk
from meshcat.servers.zmqserver import VIEWER_ROOT

from tlem import viewer
from tlem.cli import main
from tlem.errors import TlemError
from tlem.output.viewer_file import NOT_A_VIEWER_FILE, ViewerResults, load_results, save_results
from tlem.viewer.animation import key_masks

# Few frames: every check below holds for any number of them, and the animation's cost (building
# and packing it) grows with the number of frames.
WALK_FRAMES = 6


@pytest.fixture(scope="module")
def model():
    return default_model()


@pytest.fixture(scope="module")
def walk(model):
    return synthetic_walk(model, n_frames=WALK_FRAMES)


def test_results_are_checked(model):
    q = np.tile(model.neutral_configuration(), (3, 1))
    with pytest.raises(TlemError, match="q must have shape"):
        ViewerResults(time=[0, 1, 2], q=q[:, :21])
    with pytest.raises(TlemError, match="increase"):
        ViewerResults(time=[0, 0, 1], q=q)
    with pytest.raises(TlemError, match="activations"):
        ViewerResults(time=[0, 1, 2], q=q, element_names=("a", "b"), activations=np.zeros((3, 3)))
    with pytest.raises(TlemError, match="ground_reactions"):
        ViewerResults(time=[0, 1, 2], q=q, ground_reactions={"r": {"force": np.zeros((3, 3)), "cop": np.zeros(3)}})


def test_results_round_trip(tmp_path, walk):
    save_results(tmp_path, walk)
    back = load_results(tmp_path)
    np.testing.assert_array_equal(back.q, walk.q)
    np.testing.assert_array_equal(back.activations, walk.activations)
    assert back.element_names == walk.element_names
    np.testing.assert_array_equal(back.ground_reactions["l"]["cop"], walk.ground_reactions["l"]["cop"])
    np.testing.assert_array_equal(back.contact_forces["knee_r"], walk.contact_forces["knee_r"])
    with pytest.raises(TlemError, match="no such file or folder"):
        load_results(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(TlemError, match="viewer.npz"):  # a folder, but not a run's
        load_results(tmp_path / "empty")


@pytest.mark.parametrize(
    "damage",
    ["truncated", "empty", "text", "npy", "member", "plain_file"],
)
def test_a_damaged_viewer_file_is_one_line(tmp_path, capsys, walk, damage):
    """`tlem view RESULTS` on a damaged viewer.npz gave zipfile.BadZipFile (truncated) or EOFError (empty)
    tracebacks, and numpy's "pickled (object) data ... allow_pickle" advice for a text file: now one line naming it."""
    file = save_results(tmp_path / "run", walk)
    raw = file.read_bytes()
    target = tmp_path / "run"
    if damage == "truncated":
        file.write_bytes(raw[:1000])
    elif damage == "empty":
        file.write_bytes(b"")
    elif damage == "text":
        file.write_text("time,q\n0,1\n")
    elif damage == "npy":  # one array, not a zip of them
        np.save(tmp_path / "one.npy", walk.q)
        (tmp_path / "one.npy").replace(file)
    elif damage == "member":  # the directory intact, a member's compressed data overwritten
        at = raw.index(b"q.npy") + 200
        file.write_bytes(raw[:at] + bytes(64) + raw[at + 64 :])
    else:  # a plain file given as the results folder
        target = tmp_path / "notes.txt"
        target.write_text("a run's notes\n")
    with pytest.raises(TlemError) as info:
        load_results(target)
    assert str(info.value) == f"{file if damage != 'plain_file' else target}: {NOT_A_VIEWER_FILE}"
    assert main(["view", str(target), "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a tlem viewer file (damaged or truncated" in err and "Traceback" not in err
    assert not (tmp_path / "x.html").exists()


def test_paths_follow_the_muscle_set_with_wrap_arcs(model):
    """Polylines of the attached muscle set have the set's lengths (wrap arcs included) and the
    dataset's origins and insertions; the fallback draws the same end points."""
    assert model.muscles is not None
    q = model.configuration(
        {"hip_flexion_r": 40, "knee_angle_r": 90, "knee_angle_l": 60, "ankle_angle_l": 10, "hip_flexion_l": -10},
        degrees=True,
    )
    paths = viewer.muscle_paths(model, q)
    lengths = model.muscles.lengths(q)
    assert [n for n, _ in paths] == list(model.muscles.names)
    drawn = np.array([np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for _, p in paths])
    # the helix is drawn as ARC_SAMPLES chords: a little shorter than the arc, never longer
    assert np.all(drawn <= lengths + 1e-9)
    np.testing.assert_allclose(drawn, lengths, atol=1.5e-3)
    wrapped = [
        p for (_, p), n in zip(paths, model.muscles.names, strict=False) if len(p) > 2 and n.startswith("vastus")
    ]
    assert any(len(p) >= viewer.ARC_SAMPLES + 1 for p in wrapped), "the vasti should wrap over the condyles at 90 deg"
    fallback = dict(viewer.dataset_paths(model, q))
    for name, points in paths:
        np.testing.assert_allclose(points[0], fallback[name][0], atol=1e-9)
        np.testing.assert_allclose(points[-1], fallback[name][-1], atol=1e-9)


def test_left_paths_mirror_the_right_ones(model):
    paths = dict(viewer.muscle_paths(model, model.neutral_configuration()))
    for name in ("gluteus_medius_anterior_1", "rectus_femoris_1", "soleus_medialis_1"):
        right, left = paths.get(f"{name}_r"), paths.get(f"{name}_l")
        if right is None:
            continue
        np.testing.assert_allclose(left * [1, 1, -1], right, atol=1e-9)
    assert any(n.startswith("rectus_femoris") for n in paths)


def test_static_page_holds_the_scene_and_the_animation(model, walk):
    vis = viewer.recording_visualizer()
    viewer.animate(walk, model, vis=vis)
    html = viewer.static_html(vis)
    assert "MeshCat.Viewer" in html and len(html) > 1_000_000  # three.js bundle embedded
    tree = vis.window.tree
    assert tree.animation is not None  # the whole trial, as one set_animation command (at the root)
    animation = umsgpack.unpackb(tree.animation)
    paths = {a["path"] for a in animation["animations"]}
    assert "/meshcat/tlem/bones/femur_r" in paths
    assert "/meshcat/tlem/forces/grf_r" in paths
    # one group per element; its material (shared by its segments) coloured by one track
    colour_tracks = [
        t
        for a in animation["animations"]
        if a["path"].endswith("<object>")
        for t in a["clip"]["tracks"]
        if t["name"] == "s0.material.color"
    ]
    assert colour_tracks
    times = _keys(animation)
    fps = animation["animations"][0]["clip"]["fps"]
    assert len(times) == len(walk.time)  # every frame is a key of some track
    assert times[-1] / fps == pytest.approx(walk.time[-1] - walk.time[0], rel=1e-6)
    n_segments = sum(len(p) - 1 for _, p in viewer.muscle_paths(model, walk.q[0]))
    assert set(tree["meshcat"]["tlem"]["muscles"]) == set(model.muscles.names)
    groups = [umsgpack.unpackb(n.object)["object"]["object"] for n in tree["meshcat"]["tlem"]["muscles"].values()]
    assert sum(len(g["children"]) for g in groups) >= n_segments


def _keys(animation) -> np.ndarray:
    """The key times of all tracks (frames of the clip), sorted, each once."""
    out = set()
    for a in animation["animations"]:
        for t in a["clip"]["tracks"]:
            out |= set(np.frombuffer(t["times"].data, "<f4").tolist())
    return np.array(sorted(out))


def test_compact_tracks_stay_within_their_tolerance():
    # three.js interpolates linearly between the kept keys: every frame within the tolerance
    t = np.linspace(0.0, 1.0, 61)
    values = np.stack([np.sin(2 * np.pi * t), 0.3 * t**2, np.full_like(t, 0.2)], axis=1)
    tracks = np.stack([values, np.tile(values[:1], (61, 1))])  # a moving and a constant track
    keep = key_masks(tracks, 1e-3)
    assert not keep[1].any()  # a constant track is not sent
    k = np.flatnonzero(keep[0])
    assert k[0] == 0 and k[-1] == 60 and len(k) < 61
    for j in range(3):
        np.testing.assert_allclose(np.interp(np.arange(61), k, values[k, j]), values[:, j], atol=1e-3)


def test_animation_thins_frames_but_keeps_the_whole_trial(model):
    # 120 frames/s over 0.2 s (25 frames), at most 30 frames/s: every 4th frame, 7 of them, to the end
    walk = synthetic_walk(model, n_frames=25, duration=0.2)
    vis = viewer.recording_visualizer()
    viewer.animate(walk, model, vis=vis, max_fps=30, legend=False, joints=False)
    animation = umsgpack.unpackb(vis.window.tree.animation)
    times = _keys(animation)
    assert len(times) == 7
    assert times[-1] / animation["animations"][0]["clip"]["fps"] == pytest.approx(0.2)


def test_activations_must_cover_every_element(model, walk):
    bad = ViewerResults(
        time=walk.time, q=walk.q, element_names=walk.element_names[:-1], activations=walk.activations[:, :-1]
    )
    with pytest.raises(TlemError, match="no activations"):
        viewer.animate(bad, model, vis=viewer.recording_visualizer())


def _listening(port: int) -> set[str]:
    """Local addresses (hex, as /proc/net/tcp{,6} print them) listening on a TCP port."""
    out = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = open(table).read().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            address, hex_port = fields[1].split(":")
            if int(hex_port, 16) == port and fields[3] == "0A":  # LISTEN
                out.add(address)
    return out


def test_server_listens_on_loopback_only_and_opens_the_model_fast(model):
    server = viewer.start_server()
    try:
        zmq_port = int(server.zmq_url.rsplit(":", 1)[1])
        web_port = int(re.search(r":(\d+)/", server.web_url).group(1))
        assert server.web_url.startswith("http://127.0.0.1:")
        for port in (zmq_port, web_port):
            addresses = _listening(port)
            assert addresses, f"nothing listens on port {port}"
            assert addresses <= {"0100007F"}, f"port {port} listens on {addresses} (127.0.0.1 is 0100007F)"
        start = time.perf_counter()
        vis = viewer.connect(server)
        viewer.show(model, vis=vis)
        elapsed = time.perf_counter() - start
        assert elapsed < 5.0, f"the full model took {elapsed:.1f} s to open"
        html = vis.static_html()  # meshcat's own static page, from the server's scene tree
        recorded = viewer.recording_visualizer()
        viewer.show(model, vis=recorded)
        # meshcat's page: one per command, beside those in meshcat's bundle that both pages embed
        bundle = (Path(VIEWER_ROOT) / "main.min.js").read_text()
        commands = html.count("handle_command_bytearray") - bundle.count("handle_command_bytearray")
        assert commands == _scene_commands(viewer.static_html(recorded))
    finally:
        server.close()
    assert server.process.poll() is not None


def _scene_commands(page: str) -> int:
    """The number of scene commands in tlem's static page (tlem.viewer.server.packed_scene)."""
    packed = re.search(r'base64,([A-Za-z0-9+/=]+)"', page).group(1)
    body, n, at = gzip.decompress(base64.b64decode(packed)), 0, 0
    while at < len(body):
        at += 4 + struct.unpack_from("<I", body, at)[0]
        n += 1
    return n


def _decoded_commands(page: str) -> list[dict]:
    """The scene commands of tlem's static page, unpacked (msgpack)."""
    packed = re.search(r'base64,([A-Za-z0-9+/=]+)"', page).group(1)
    body, out, at = gzip.decompress(base64.b64decode(packed)), [], 0
    while at < len(body):
        n = struct.unpack_from("<I", body, at)[0]
        out.append(umsgpack.unpackb(body[at + 4 : at + 4 + n]))
        at += 4 + n
    return out


def test_view_command_writes_a_page(tmp_path, capsys, walk):
    out = tmp_path / "neutral.html"
    assert main(["view", "--html", str(out), "--no-joints"]) == 0
    assert out.stat().st_size > 1_000_000 and "wrote" in capsys.readouterr().out
    save_results(tmp_path / "run", walk)
    assert main(["view", str(tmp_path / "run"), "--html", str(tmp_path / "walk.html")]) == 0
    # the walk's page holds one animation of the saved run (its bones, its duration); the neutral page none
    commands = _decoded_commands((tmp_path / "walk.html").read_text())
    animations = [c for c in commands if c.get("type") == "set_animation"]
    assert len(animations) == 1
    assert "/meshcat/tlem/bones/femur_r" in {a["path"] for a in animations[0]["animations"]}
    times = _keys(animations[0])
    assert times[-1] / animations[0]["animations"][0]["clip"]["fps"] == pytest.approx(walk.time[-1] - walk.time[0])
    assert not [c for c in _decoded_commands(out.read_text()) if c.get("type") == "set_animation"]
    assert main(["view", str(tmp_path / "missing"), "--html", str(tmp_path / "x.html")]) == 2
    assert main(["view", "--html", str(tmp_path / "x.png")]) == 2
    assert "missing: no such file or folder" in capsys.readouterr().err


def test_trunk_is_drawn_as_its_inertia_ellipsoid(model):
    # the uniform solid ellipsoid of the HAT's mass with these semi-axes has the HAT's inertia tensor
    radii, placement = viewer.scene.inertia_ellipsoid(model.pin_model, "hat")
    frame = model.pin_model.frames[model.pin_model.getFrameId("hat")]
    hat = model.pin_model.inertias[frame.parentJoint]
    a2 = radii**2
    principal = hat.mass / 5.0 * np.array([a2[1] + a2[2], a2[0] + a2[2], a2[0] + a2[1]])
    rot = placement[:3, :3]
    np.testing.assert_allclose(rot @ np.diag(principal) @ rot.T, hat.inertia, atol=1e-9)
    np.testing.assert_allclose(placement[:3, 3], hat.lever, atol=1e-12)
    assert 0.2 < 2 * radii.max() < 1.0  # m: a trunk's length, not a point or a room
    vis = viewer.recording_visualizer()
    viewer.show(model, vis=vis)
    assert vis.window.tree["meshcat"]["tlem"]["bones"]["hat"]["trunk"].object is not None
