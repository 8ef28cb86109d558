"""arthro.OsimModel against `arthro model paths` / `arthro model id` on lenhart2015, and its
moment arms against central differences of its own lengths."""

import numpy as np
import pytest

import arthro

from conftest import REPO

DATA = REPO / "crates" / "musculo" / "data" / "lenhart2015"
OSIM = DATA / "lenhart2015.osim"
IK = DATA / "motion_data" / "overground_17_ik.mot"
LOADS = DATA / "motion_data" / "overground_17_ext_loads.xml"


def read_sto(path):
    """An OpenSim storage file as a dict of float arrays (its own small reader)."""
    lines = path.read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    header = lines[end + 1].split("\t")
    values = np.array([[float(v) for v in line.split("\t")] for line in lines[end + 2:] if line])
    return {name: values[:, i] for i, name in enumerate(header)}


@pytest.fixture(scope="module")
def model():
    return arthro.OsimModel(OSIM)


def test_the_model_lists_its_coordinates_paths_and_muscles(model):
    assert "knee_flex_r" in model.coordinate_names
    assert len(model.muscle_names) == 44  # the right leg's 44 muscles (the model's README)
    assert len(model.path_names) > len(model.muscle_names)  # the ligaments' paths too
    assert len(model.default_coordinates()) == len(model.coordinate_names)
    assert "OsimModel(" in repr(model)


def test_path_tables_equal_the_cli(cli, model, tmp_path):
    cli("model", "paths", "--model", OSIM, "--coordinates", IK, "-o", tmp_path,
        "--moment-arm", "knee_flex_r")
    got = model.path_tables(IK, ["knee_flex_r"])
    for got_t, file in [(got["lengths"], "lengths.sto"),
                        (got["moment_arms"]["knee_flex_r"], "moment_arms_knee_flex_r.sto")]:
        expected = read_sto(tmp_path / file)
        expected["time_s"] = expected.pop("time")
        assert set(got_t) == set(expected), file
        for name, v in expected.items():
            np.testing.assert_allclose(got_t[name], v, rtol=1e-9, atol=1e-12, err_msg=name)


def test_moment_arms_are_minus_the_length_derivative_where_no_path_wraps(model):
    # Independent of the exact moment-arm code: central differences of the lengths (m per rad).
    # Over a wrap object the moment arm is OpenSim's (unit-tension generalized force), which
    # is -dL/dq only for a shortest wrapped path: those paths are left out (they are checked
    # against OpenSim 4.6 itself in crates/musculo/tests/opensim_reference.rs).
    q = model.default_coordinates()
    k = model.coordinate_names.index("knee_flex_r")
    q[k] = 0.6
    lengths, arms = model.paths(q, ["knee_flex_r"])
    h = 1e-6
    qp, qm = q.copy(), q.copy()
    qp[k] += h
    qm[k] -= h
    fd = -(model.paths(qp)[0] - model.paths(qm)[0]) / (2 * h)
    wraps = [max(w) for w in zip(*(model.active_wraps(x) for x in (q, qp, qm)))]
    straight = np.array([w == 0 for w in wraps])
    assert straight.sum() > 50, straight.sum()
    np.testing.assert_allclose(arms["knee_flex_r"][straight], fd[straight], atol=1e-8)
    assert np.all(lengths > 0)
    # the patellar tendon pulls the tibia into extension: a negative moment arm about flexion
    assert arms["knee_flex_r"][model.path_names.index("PT1")] < -0.01


def test_inverse_dynamics_equals_the_cli(cli, model, tmp_path):
    out = tmp_path / "id.sto"
    cli("model", "id", "--model", OSIM, "--coordinates", IK, "--external-loads", LOADS,
        "--lowpass", "6", "-o", out)
    got = model.inverse_dynamics(IK, external_loads=LOADS, lowpass_hz=6.0)
    expected = read_sto(out)
    expected["time_s"] = expected.pop("time")
    assert set(got) == set(expected)
    for name, v in expected.items():
        np.testing.assert_allclose(got[name], v, rtol=1e-9, atol=1e-9, err_msg=name)


def test_bad_input_raises_with_the_reason(model, tmp_path):
    with pytest.raises(arthro.ArthroError, match="not a coordinate"):
        model.paths(model.default_coordinates(), ["no_such_coordinate"])
    with pytest.raises(arthro.ArthroError, match="values"):
        model.paths([0.0, 1.0])
    with pytest.raises(arthro.ArthroError, match="lowpass"):
        model.inverse_dynamics(IK, lowpass_hz=-1.0)
    with pytest.raises(arthro.ArthroError):
        arthro.OsimModel(tmp_path / "missing.osim")


SETTINGS = DATA / "walking_comak_settings.xml"


def test_comak_equals_the_cli_on_a_short_window(cli, tmp_path):
    # The walking example's first five frames (1.21-1.25 s), through the library and the CLI.
    cli("comak", "--settings", SETTINGS, "--results-dir", tmp_path, "--stop", "1.25",
        "--no-progress")
    got = arthro.comak(SETTINGS, stop=1.25)
    assert len(got["time_s"]) == 5
    assert all(got["converged"])
    assert got["settle"]["converged"]
    prefix = next(tmp_path.glob("*_activation.sto")).name[: -len("_activation.sto")]
    act = read_sto(tmp_path / f"{prefix}_activation.sto")
    np.testing.assert_allclose(got["time_s"], act["time"], atol=1e-12)
    for name, v in got["activation"].items():
        np.testing.assert_allclose(v, act[f"/forceset/{name}"], rtol=1e-9, atol=1e-12,
                                   err_msg=name)
    conv = read_sto(tmp_path / f"{prefix}_convergence.sto")
    np.testing.assert_allclose(got["kkt_residual"], conv["kkt_residual"], rtol=1e-9)
    # Tibiofemoral contact in the casting (tibia) frame: compressive, of body-weight size.
    tf = got["contact"]["tf_contact"]
    assert tf["force_N"].shape == (5, 3)
    assert np.all(np.linalg.norm(tf["force_N"], axis=1) > 100.0)
    assert np.all(tf["area_mm2"] > 10.0) and np.all(tf["peak_pressure_MPa"] > 0.1)
    with pytest.raises(arthro.ArthroError):
        arthro.comak(tmp_path / "missing.xml")
