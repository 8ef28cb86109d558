"""arthro.simulate against `arthro simulate` on the examples of docs/simulate.md."""

import csv
import math
import re
import warnings

import numpy as np
import pytest

import arthro

from conftest import REPO


def doc_files():
    """The files of docs/simulate.md's ```lang file=NAME blocks."""
    text = (REPO / "docs" / "simulate.md").read_text()
    return {m[1]: m[2] for m in re.finditer(r"```\w+ file=(\S+)\n(.*?)```", text, re.S)}


@pytest.fixture(scope="module")
def examples(tmp_path_factory):
    out = tmp_path_factory.mktemp("simulate")
    files = doc_files()
    for name in ("trial.csv", "model.toml", "scenario.toml"):
        (out / name).write_text(files[name])
    return out


def read_csv(path):
    """A CSV with `#` metadata lines as a dict of float arrays."""
    with open(path) as f:
        rows = list(csv.reader(line for line in f if not line.startswith("#")))
    header, values = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    return {name: values[:, i] for i, name in enumerate(header)}


def model():
    # model.toml of docs/simulate.md: the ultra-congruent preset at 2 mm, Fregly law
    return arthro.ContactModel.from_preset("ultra-congruent", law="fregly", element_size=2.0)


def assert_same(got, expected):
    assert list(got) == list(expected)
    for name, values in expected.items():
        np.testing.assert_allclose(np.asarray(got[name]), values, rtol=1e-12, atol=1e-12,
                                   err_msg=name)


@pytest.mark.parametrize("scenario", ["lc", "ldcs", "scenario.toml"])
def test_simulate_equals_cli(cli, examples, scenario):
    arg = examples / scenario if scenario.endswith(".toml") else scenario
    out = examples / f"out_{scenario}.csv"
    cli("simulate", "--model", examples / "model.toml", "--trial", examples / "trial.csv",
        "--scenario", arg, "-o", out)
    got = arthro.simulate(model(), examples / "trial.csv", arg, as_frame=False)
    assert_same(got, read_csv(out))
    assert np.all(got["status"] == 0)


def test_trial_mapping_and_scenario_mapping_equal_files(examples):
    columns = read_csv(examples / "trial.csv")
    from_file = arthro.simulate(model(), str(examples / "trial.csv"),
                                examples / "scenario.toml", as_frame=False)
    scenario = {
        "fe": {"control": "displacement"},
        "aa": {"control": "load"},
        "ie": {"control": "tracked", "stiffness": 5.0, "bound": 0.5},
        "ml": {"control": "free"},
        "ap": {"control": "tracked", "stiffness": 100.0, "bound": 0.5},
        "si": {"control": "load"},
    }
    from_mapping = arthro.simulate(model(), columns, scenario, as_frame=False)
    assert_same(from_mapping, from_file)


def test_load_control_carries_the_applied_load(examples):
    got = arthro.simulate(model(), examples / "trial.csv", "lc", as_frame=False)
    trial = read_csv(examples / "trial.csv")
    # SI under load control: the contact's axial force balances the measured compression
    np.testing.assert_allclose(got["force_axial_N"], -trial["force_si_N"], atol=1e-2)
    # FE is prescribed
    np.testing.assert_allclose(got["fe_deg"], trial["fe_deg"], atol=1e-9)


def test_pandas_dataframe_when_installed(examples):
    pd = pytest.importorskip("pandas")
    df = arthro.simulate(model(), examples / "trial.csv", "lc")
    assert isinstance(df, pd.DataFrame) and len(df) == 6 and "status" in df.columns


def test_failed_frames_are_marked_and_warned(examples):
    # the femur starts 20 mm above the insert under displacement control: no contact
    columns = read_csv(examples / "trial.csv")
    columns["si_mm"] = columns["si_mm"] + 20.0
    with pytest.warns(RuntimeWarning, match="frames failed"):
        got = arthro.simulate(model(), columns, "fregly-displacement", as_frame=False)
    assert np.all(got["status"] != 0)


# Error paths


def test_missing_trial_file_names_it(tmp_path):
    with pytest.raises(arthro.ArthroError, match="nothere.csv"):
        arthro.simulate(model(), tmp_path / "nothere.csv", "lc")


def test_missing_channel_is_named(examples):
    columns = read_csv(examples / "trial.csv")
    del columns["force_ap_N"]
    with pytest.raises(arthro.ArthroError, match="force_ap_N"):
        arthro.simulate(model(), columns, "lc")


def test_trial_without_time_raises():
    with pytest.raises(arthro.ArthroError, match="time_s"):
        arthro.simulate(model(), {"fe_deg": [0.0, 1.0]}, "lc")


@pytest.mark.parametrize(
    "scenario,message",
    [
        ("walk", "neither a preset"),
        ({"fe": {"control": "sliding"}}, "scenario mapping"),
        (42, "a scenario is"),
    ],
)
def test_invalid_scenario_raises(examples, scenario, message):
    with pytest.raises(arthro.ArthroError, match=message):
        arthro.simulate(model(), examples / "trial.csv", scenario)


def test_simulate_takes_a_model_file_with_ligaments_as_the_cli_does(cli, examples):
    # model_stl.toml of docs/simulate.md: STL surfaces, a linear layer, an MCL and a start pose.
    files = doc_files()
    (examples / "model_stl.toml").write_text(files["model_stl.toml"])
    cli("mesh", "implant", "--preset", "ultra-congruent", "--element-size", "2", "--out-dir",
        examples)
    out = examples / "out_ligament.csv"
    cli("simulate", "--model", examples / "model_stl.toml", "--trial", examples / "trial.csv",
        "--scenario", "lc", "-o", out)
    got = arthro.simulate(examples / "model_stl.toml", examples / "trial.csv", "lc",
                          as_frame=False)
    expected = read_csv(out)
    assert "ligament_MCL_N" in got
    assert_same(got, expected)
    # Through the file the ligament carries load: the MCL is strained at the nominal pose.
    assert np.all(got["ligament_MCL_N"] > 0)
    with pytest.raises(arthro.ArthroError, match="model"):
        arthro.simulate(42, examples / "trial.csv", "lc")
