"""arthro.ContactModel against `arthro contact --json` on the same STL files, and its errors."""

import json
import math

import numpy as np
import pytest

import arthro

POSES = [
    {"si": 37.0},
    {"fe": 10, "si": 37.0},
    {"fe": 30, "aa": 0.5, "ie": 3, "ml": 0.4, "ap": -1.5, "si": 36.9},
    {"fe": 60, "ie": -5, "ap": 2.0, "si": 37.1},
    {"fe": 0, "si": 40.0},  # lifted: no contact
]
LAWS = ["linear", "fregly", "log"]


def pose_arg(pose):
    return ",".join(f"{k}={v}" for k, v in pose.items())


def same(actual, expected):
    """Same computation on the same files: equal to the last bits up to JSON's round trip."""
    if expected is None:
        assert actual is None
        return
    np.testing.assert_allclose(actual, expected, rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("pose", POSES, ids=pose_arg)
def test_evaluate_equals_cli_json(cli, implant_stl, law, pose):
    femur, insert = implant_stl
    model = arthro.ContactModel.from_stl(femur, insert, "mm", law=law, thickness=6.0)
    expected = json.loads(
        cli("contact", "--femur", femur, "--insert", insert, "--units", "mm", "--law", law,
            "--thickness", "6", "--pose", pose_arg(pose), "--json").stdout
    )
    got = model.evaluate(pose).to_dict()
    for key, value in expected.items():
        same(got[key], value)
    if pose["si"] > 39:
        assert got["active_elements"] == 0 and got["cop_mm"] is None
    else:
        assert got["active_elements"] > 0


def test_cli_options_window_modulus_poisson(cli, implant_stl):
    femur, insert = implant_stl
    pose = {"fe": 15, "si": 36.95}
    model = arthro.ContactModel.from_stl(
        femur, insert, "mm", law="linear", modulus=600.0, poisson=0.4, thickness=8.0, window=2.0
    )
    expected = json.loads(
        cli("contact", "--femur", femur, "--insert", insert, "--units", "mm", "--modulus", "600",
            "--poisson", "0.4", "--thickness", "8", "--window", "2", "--pose", pose_arg(pose),
            "--json").stdout
    )
    got = model.evaluate(pose).to_dict()
    for key, value in expected.items():
        same(got[key], value)


def test_pose_forms_agree(implant_stl):
    femur, insert = implant_stl
    model = arthro.ContactModel.from_stl(femur, insert, "mm")
    a = model.evaluate({"fe": 20, "ie": 2, "si": 37.0})
    b = model.evaluate([20, 0, 2, 0, 0, 37.0])
    c = model.evaluate({"fe_deg": 20, "ie_deg": 2, "si_mm": 37.0})
    for r in (b, c):
        np.testing.assert_array_equal(r.force_N, a.force_N)
        np.testing.assert_array_equal(r.pressure_MPa, a.pressure_MPa)


def test_preset_result_arrays_are_consistent():
    model = arthro.ContactModel.from_preset("ultra-congruent", law="fregly", element_size=2.0)
    r = model.evaluate({"si": 37.0})
    p = r.pressure_MPa
    assert p.shape == (model.n_elements,) and r.depth_mm.shape == p.shape
    assert model.element_centroids_mm.shape == (model.n_elements, 3)
    assert model.element_areas_mm2.shape == model.element_thickness_mm.shape == p.shape
    assert r.peak_pressure_MPa == p.max() and r.active_elements == np.count_nonzero(p)
    assert np.all(r.depth_mm[p > 0] > 0)
    # compartments add up to the whole insert
    np.testing.assert_allclose(r.medial.force_N + r.lateral.force_N, r.force_N, rtol=1e-12)
    assert math.isclose(r.medial.area_mm2 + r.lateral.area_mm2, r.area_mm2, rel_tol=1e-12)
    # the preset is symmetric about x = 0: at the neutral pose both condyles carry the same load
    assert math.isclose(r.medial.axial_force_N, r.lateral.axial_force_N, rel_tol=1e-9)
    assert r.axial_force_N > 0 and r.force_N[2] < 0
    # the area is the sum of the areas of the elements in contact
    assert math.isclose(r.area_mm2, model.element_areas_mm2[p > 0].sum(), rel_tol=1e-12)


def test_deeper_is_stiffer():
    model = arthro.ContactModel.from_preset("cruciate-retaining", element_size=2.0)
    si0 = 0.0
    # find the contact height of the preset by lowering the femur until it touches
    for si in np.arange(45.0, 20.0, -0.25):
        if model.evaluate({"si": si}).active_elements > 0:
            si0 = si
            break
    assert si0 > 0
    forces = [model.evaluate({"si": si0 - d}).axial_force_N for d in (0.05, 0.1, 0.2)]
    assert forces[0] < forces[1] < forces[2]


# Error paths


@pytest.mark.parametrize(
    "call,message",
    [
        (lambda: arthro.ContactModel.from_preset("posterior-stabilised"), "unknown implant preset"),
        (lambda: arthro.ContactModel.from_preset("ultra-congruent", law="hertz"), "unknown law"),
        (lambda: arthro.ContactModel.from_preset("ultra-congruent", poisson=0.5), "poisson"),
        (lambda: arthro.ContactModel.from_preset("ultra-congruent", element_size=2, window=0),
         "window"),
        (lambda: arthro.ContactModel.from_stl("nowhere/femur.stl", "nowhere/insert.stl", "mm"),
         "nowhere/femur.stl"),
    ],
)
def test_invalid_model_raises_arthro_error(call, message):
    with pytest.raises(arthro.ArthroError) as info:
        call()
    assert message in str(info.value)


def test_unknown_units_raise(implant_stl):
    femur, insert = implant_stl
    with pytest.raises(arthro.ArthroError, match="cm"):
        arthro.ContactModel.from_stl(femur, insert, "cm")


@pytest.mark.parametrize(
    "pose,message",
    [
        ({"flexion": 10}, "unknown pose key"),
        ([0, 0, 0, 0, 37], "six numbers"),
        ({"si": float("nan")}, "not finite"),
        ("fe=10", "mapping"),
    ],
)
def test_invalid_pose_raises(pose, message):
    model = arthro.ContactModel.from_preset("ultra-congruent", element_size=2.0)
    with pytest.raises(arthro.ArthroError, match=message):
        model.evaluate(pose)


def test_overclosure_raises_like_the_cli(cli, implant_stl):
    femur, insert = implant_stl
    # the femur 7 mm into the 6 mm log layer (contact height 37.2 mm): the law has no value
    model = arthro.ContactModel.from_stl(femur, insert, "mm", law="log", window=8.0)
    with pytest.raises(arthro.ArthroError, match="could not be evaluated"):
        model.evaluate({"si": 30.0})
    p = cli("contact", "--femur", femur, "--insert", insert, "--units", "mm", "--law", "log",
            "--window", "8", "--pose", "si=30", "--json", check=False)
    assert p.returncode != 0 and "could not be evaluated" in p.stderr
