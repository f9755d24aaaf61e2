"""Path refinements read from TOML (tlem.model.path_refinements): applied to the dataset, mirrored, scaled,
and refused with one line naming the file when malformed."""

import numpy as np
import pytest

from tlem.errors import TlemError
from tlem.model.build import build_model
from tlem.model.dataset import load_dataset
from tlem.model.path_refinements import refine
from tlem.model.scaling import scale_dataset


def write(tmp_path, text):
    (tmp_path / "a.toml").write_text(text)
    return tmp_path


GOOD = """
[[refinement]]
elements = ["sartorius"]
reason = "test: a via point half-way"
source = "test"
via = [{segment = "femur", position_m = [0.03, -0.20, 0.0], after = %d}]
"""


def test_a_via_point_is_inserted_mirrored_and_scaled(tmp_path):
    raw = load_dataset(refined=False)
    element = raw.element("sartorius_1")
    after = next(k for k, p in enumerate(element.points) if p.segment == "femur") - 1 \
        if any(p.segment == "femur" for p in element.points) else 0
    ds = refine(raw, write(tmp_path, GOOD % after))
    new = ds.element("sartorius_1")
    assert len(new.points) == len(element.points) + 1
    assert new.points[after + 1].segment == "femur"
    np.testing.assert_allclose(new.points[after + 1].position, [0.03, -0.20, 0.0])
    assert any("sartorius" in n and "test: a via point" in n for n in ds.notes)
    # the model: right and left mirrored (z -> -z in the segment frames), and scaled with the femur
    model = build_model(dataset=ds)
    mm = model.muscles.mmodel
    r, l = mm.elements[mm.index("sartorius_1_r")], mm.elements[mm.index("sartorius_1_l")]
    np.testing.assert_allclose(r.points[after + 1].position * [1, 1, -1], l.points[after + 1].position)
    scaled = scale_dataset(ds, {"femur": np.array([1.1, 1.2, 1.0])})
    np.testing.assert_allclose(scaled.element("sartorius_1").points[after + 1].position, [0.033, -0.24, 0.0])


@pytest.mark.parametrize("text, words", [
    ("[[refinement]]\nelements = ['sartorius']\nsource = 's'\n", ["reason"]),
    ("[[refinement]]\nelements = ['sartorious']\nreason = 'r'\nsource = 's'\n", ["sartorious", "no element"]),
    ("[[refinement]]\nelements = ['sartorius']\nreason = 'r'\nsource = 's'\nvia = [{segment='femur', "
     "position_m=[0,0,0], after=9}]\n", ["after"]),
    ("[[refinement]]\nelements = ['sartorius']\nreason = 'r'\nsource = 's'\ncylinder = {name='iliopsoas', "
     "segment='femur', centre_m=[0,0,0], axis=[0,0,1], radius_m=0.02, side=[1,0,0]}\n", ["Table A5"]),
    ("[[refinement]]\nelements = ['sartorius']\nreason = 'r'\nsource = 's'\nwrap = 1\n", ["unknown key"]),
    ("[[refinement\n", ["not valid TOML"]),
    ("[[refinement]]\nelements = ['gluteus_medius_anterior']\nreason = 'r'\nsource = 's'\norigin_m = [0, 0, 0]\n",
     ["origin_m", "one element", "names 6"]),
    ("[[refinement]]\nelements = ['gluteus_medius_anterior_1']\nreason = 'r'\nsource = 's'\norigin_m = [0, 0]\n",
     ["origin_m", "three numbers"]),
    ("[[refinement]]\nelements = ['sartorius']\nreason = 'r'\nsource = 's'\nsphere = {name='s1', segment='femur', "
     "centre_m=[0,0,0], radius_m=0.5}\n", ["sphere.radius_m"]),
    ("[[refinement]]\nelements = ['sartorius']\nreason = 'r'\nsource = 's'\nsphere = {name='s1', segment='femur', "
     "centre_m=[0,0,0], radius_m=0.02}\ncylinder = {name='c1', segment='femur', centre_m=[0,0,0], axis=[0,0,1], "
     "radius_m=0.02, side=[1,0,0]}\n", ["not both"]),
    ("[[refinement]]\nelements = ['sartorius']\nreason = 'r'\nsource = 's'\nsphere = {name='s1', segment='femur', "
     "centre_m=[0,0,0], radius_m=0.02}\n[[refinement]]\nelements = ['gracilis']\nreason = 'r'\nsource = 's'\n"
     "sphere = {name='s1', segment='femur', centre_m=[0,0,0.01], radius_m=0.02}\n", ["'s1'", "another wrapping surface"]),
])
def test_bad_refinements_name_the_file(tmp_path, text, words):
    folder = write(tmp_path, text)
    with pytest.raises(TlemError) as error:
        refine(load_dataset(refined=False), folder)
    assert str(folder / "a.toml") in str(error.value)
    for w in words:
        assert w in str(error.value)


def test_shipped_refinements_have_reasons_and_sources():
    ds = load_dataset()
    refinements = [n for n in ds.notes if n.startswith("path refinement")]
    for note in refinements:
        assert "[" in note and note.rstrip().endswith("]")


def test_an_added_cylinder_is_wrapped_on_both_sides(tmp_path):
    raw = load_dataset(refined=False)
    head = raw.joints["hip"].centre["femur"]
    text = f"""
[[refinement]]
elements = ["rectus_femoris_1"]
reason = "test"
source = "test"
cylinder = {{name = "head_test", segment = "femur", centre_m = {list(map(float, head))}, axis = [0, 0, 1], radius_m = 0.03, side = [1, 0, 0]}}
"""
    ds = refine(raw, write(tmp_path, text))
    assert ds.element("rectus_femoris_1").cylinder == "head_test" and ds.cylinders["head_test"].side is not None
    model = build_model(dataset=ds)
    mm = model.muscles.mmodel
    for side in "rl":
        e = mm.elements[mm.index(f"rectus_femoris_1_{side}")]
        assert e.wrap.surface == f"head_test_{side}"
    lengths = model.muscles.lengths(model.neutral_configuration())
    assert np.isfinite(lengths).all()
    i, j = mm.index("rectus_femoris_1_r"), mm.index("rectus_femoris_1_l")
    assert lengths[i] == pytest.approx(lengths[j], rel=1e-9)


def test_a_moved_origin_replaces_the_first_point_on_its_segment(tmp_path):
    raw = load_dataset(refined=False)
    before = raw.element("gluteus_medius_anterior_6")
    ds = refine(raw, write(tmp_path, "[[refinement]]\nelements = ['gluteus_medius_anterior_6']\nreason = 'r'\n"
                                     "source = 's'\norigin_m = [-0.01, 0.004, 0.125]\n"))
    after = ds.element("gluteus_medius_anterior_6")
    assert after.points[0].segment == before.points[0].segment == "pelvis"
    np.testing.assert_allclose(after.points[0].position, [-0.01, 0.004, 0.125])
    assert [p.position.tolist() for p in after.points[1:]] == [p.position.tolist() for p in before.points[1:]]


def test_the_shipped_tlem21_origins_lie_on_the_pelvis():
    """TLEM 2.1's origins (tlem21_origins.toml) lie on the TLEM 2.0 pelvis: within the bone-clearance threshold
    (3 mm, tlem.analyses.bone_clearance: a decimated mesh and digitised points each carry about a millimetre),
    except gluteus_medius_anterior_1, published 3.8 mm inside the mesh's iliac crest and listed as such on the
    bone-clearance page and in decisions.md (the one known exception, kept as published)."""
    trimesh = pytest.importorskip("trimesh")
    ds = load_dataset()
    mesh = trimesh.load(str(ds.meshes["pelvis"]), process=False, force="mesh")  # the dataset's pelvis frame
    raw = load_dataset(refined=False)
    moved = [e.name for e in ds.elements if e.points[0].position.tolist() != raw.element(e.name).points[0].position.tolist()]
    assert len(moved) == 8
    for name in moved:
        point = ds.element(name).points[0].position
        _, distance, _ = trimesh.proximity.closest_point(mesh, point[None])
        if name == "gluteus_medius_anterior_1":
            assert 0.003 < distance[0] < 0.004, distance[0]  # the documented exception (3.8 mm)
        else:
            assert distance[0] < 0.003, (name, distance[0])


def test_an_added_sphere_is_wrapped_on_both_sides_and_scales(tmp_path):
    """A refinement's sphere: both sides' elements wrap over it (mirrored), the same sphere may be named again by
    another refinement, and a subject's scaling scales its centre with the segment and its radius by the
    geometric mean of the segment's factors (as a cylinder's)."""
    from muscles import Sphere

    raw = load_dataset(refined=False)
    head = [float(x) for x in raw.joints["hip"].centre["femur"]]
    sphere = f"sphere = {{name = 'head_test', segment = 'femur', centre_m = {head}, radius_m = 0.024}}"
    text = "\n".join(f"[[refinement]]\nelements = ['{e}']\nreason = 'test'\nsource = 'test'\n{sphere}\n"
                      for e in ("gemellus_superior", "gemellus_inferior"))
    ds = refine(raw, write(tmp_path, text))
    assert list(ds.spheres) == ["head_test"] and ds.element("gemellus_inferior_1").cylinder == "head_test"
    model = build_model(dataset=ds)
    mm = model.muscles.mmodel
    surfaces = {c.name: c for c in mm.surfaces}
    for side in "rl":
        assert isinstance(surfaces[f"head_test_{side}"], Sphere)
        e = mm.elements[mm.index(f"gemellus_superior_1_{side}")]
        assert e.wrap.surface == f"head_test_{side}" and e.wrap.side == 1
    np.testing.assert_allclose(surfaces["head_test_l"].centre, surfaces["head_test_r"].centre * [1, 1, -1])
    lengths = model.muscles.lengths(model.neutral_configuration())
    i, j = mm.index("gemellus_superior_1_r"), mm.index("gemellus_superior_1_l")
    assert lengths[i] == pytest.approx(lengths[j], rel=1e-9)
    factors = np.array([1.1, 1.2, 0.9])
    scaled = scale_dataset(ds, {"femur": factors}).spheres["head_test"]
    np.testing.assert_allclose(scaled.centre, factors * head)
    assert scaled.radius == pytest.approx(0.024 * np.prod(factors) ** (1 / 3))
