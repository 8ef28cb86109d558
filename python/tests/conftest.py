"""Shared fixtures: the `arthro` command-line tool, the reference the module is compared with."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """A function running `arthro ARGS...` and returning the completed process.

    The binary is $ARTHRO_CLI, else the workspace's target/release/arthro (built by `.ci/run`'s
    `cargo test --workspace --release`), else `cargo run --release -p arthro-cli --`.
    """
    exe = os.environ.get("ARTHRO_CLI")
    if exe:
        prefix = [exe]
    elif (REPO / "target" / "release" / "arthro").exists():
        prefix = [str(REPO / "target" / "release" / "arthro")]
    elif shutil.which("cargo"):
        prefix = ["cargo", "run", "--quiet", "--release", "-p", "arthro-cli", "--"]
    else:
        pytest.fail("no arthro CLI: set ARTHRO_CLI or build it with cargo build --release -p arthro-cli")

    def run(*args, check=True):
        p = subprocess.run(prefix + [str(a) for a in args], cwd=REPO, capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"arthro {' '.join(map(str, args))} failed:\n{p.stderr}")
        return p

    return run


@pytest.fixture(scope="session")
def implant_stl(cli, tmp_path_factory):
    """The ultra-congruent preset's surfaces at 2 mm elements, written by `arthro mesh implant`."""
    out = tmp_path_factory.mktemp("uc")
    cli("mesh", "implant", "--preset", "ultra-congruent", "--element-size", "2", "--out-dir", out)
    return out / "femur.stl", out / "insert.stl"
