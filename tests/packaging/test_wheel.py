"""A wheel of physlearn works on its own: built from a copy of the checkout, installed in a fresh virtual
environment, and run from an empty temporary directory, it finds its reference data and configs inside itself.

The fresh venv gets physlearn from the wheel only; its dependencies (torch, ray, pymunk...) come from the
environment running the tests through a ``.pth`` line, so nothing is downloaded or reinstalled. A ``.pth`` line
adds a directory to ``sys.path`` without running that directory's own ``.pth`` files, so an editable install of
physlearn in the test environment stays invisible to the fresh venv. About 30 s on the loaded 2-core machine.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest
from under_test import CHECKOUT, needs_checkout

pytestmark = [
    pytest.mark.timeout(300),  # a bound for a wedged subprocess; it takes about 30 s
    needs_checkout,  # builds the wheel from the checkout
]

#: What a copy of the checkout leaves out: at its top, environments, outputs and build leftovers (not
#: physlearn/data!); anywhere, caches.
TOP_LEVEL_NOT_SOURCE = {".git", ".venv", "runs", "data", "checkpoints", "build", "dist"}
CACHES = shutil.ignore_patterns("__pycache__", ".pytest_cache", "*.egg-info")
SPEC = {
    "setup": [3, 0, -3, 0, 0, 3, "A"],
    "start": {"pos": [[1, 1], [2, 2], [3, 3], [4, 1]], "vel": [[0, 0], [1, 0], [0, 1], [2, 2]]},
    "actions": [1, 1, 5, 0],
}


def _run(args: list[str], cwd: Path, env: dict[str, str], timeout: float = 240) -> subprocess.CompletedProcess:
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{args}: exit {done.returncode}\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
    return done


def _not_source(directory: str, names: list[str]) -> set[str]:
    ignored = set(CACHES(directory, names))
    return ignored | (TOP_LEVEL_NOT_SOURCE & set(names)) if Path(directory) == CHECKOUT else ignored


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, dict[str, str], Path]:
    """(the fresh venv's bin dir, an environment without the checkout on it, the built wheel)."""
    root = tmp_path_factory.mktemp("wheel")
    source = root / "src"
    shutil.copytree(CHECKOUT, source, symlinks=True, ignore=_not_source)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    # the build runs in the test environment (setuptools is in the test extra): no download, no isolation
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(root / "dist"),
            str(source),
        ],
        root,
        env,
    )
    (wheel,) = (root / "dist").glob("physlearn-*.whl")

    venv = root / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], root, env)
    bin_dir = venv / ("Scripts" if os.name == "nt" else "bin")
    purelib = Path(
        _run(
            [str(bin_dir / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], root, env
        ).stdout.strip()
    )
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (purelib / "_physlearn_test_deps.pth").write_text("\n".join(sorted(deps)) + "\n")
    # pip itself comes through the .pth; it installs into the fresh venv (its sys.prefix). --ignore-installed: the
    # test environment's own physlearn (editable, or a wheel's under scripts/check_wheel.sh) is visible through the
    # .pth too, and pip would take it as the requirement met; the fresh venv's copy comes first on sys.path.
    install = ["install", "--no-deps", "--no-index", "--ignore-installed", str(wheel)]
    _run([str(bin_dir / "python"), "-m", "pip", *install], root, env)
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    return bin_dir, env, wheel


def test_wheel_carries_reference_data_configs_and_type_marker(installed):
    _, _, wheel = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    for name in (
        "box2d_trajectories.json",
        "box2d_dev_trials.json.xz",
        "world_setups.json",
        "starting_states.json",
        "bramley_strategies.json",
    ):
        assert f"physlearn/reference/{name}" in names
    shipped = {n for n in names if n.startswith("physlearn/configs/") and n.endswith(".yaml")}
    configs = CHECKOUT / "configs"
    in_checkout = {f"physlearn/configs/{p.relative_to(configs).as_posix()}" for p in configs.rglob("*.yaml")}
    assert shipped == in_checkout and "physlearn/configs/catch.yaml" in shipped
    assert "physlearn/py.typed" in names


def test_installed_package_is_the_wheel_and_finds_configs_by_name(installed, tmp_path):
    bin_dir, env, _ = installed
    probe = (
        "import json, physlearn, physlearn.paths as p\n"
        "from physlearn.config import load_config\n"
        "from physlearn.config_files import resolve_config_path\n"
        "from physlearn.training.catch import CatchConfig\n"
        "path = resolve_config_path('catch')\n"
        "print(json.dumps({'package': physlearn.__file__, 'config': path, 'reference': str(p.BOX2D_TRAJECTORIES),"
        " 'exists': p.BOX2D_TRAJECTORIES.is_file(), 'workers': load_config(CatchConfig, path).rollout.workers}))\n"
    )
    found = json.loads(_run([str(bin_dir / "python"), "-c", probe], tmp_path, env).stdout)
    venv = bin_dir.parent.resolve()
    for key in ("package", "config", "reference"):
        assert Path(found[key]).resolve().is_relative_to(venv), (key, found[key])
    assert found["exists"] and found["workers"] >= 1


def test_fidelity_and_simulate_run_from_an_empty_directory(installed, tmp_path):
    bin_dir, env, _ = installed
    physlearn = str(bin_dir / "physlearn")
    fidelity = _run([physlearn, "fidelity"], tmp_path, env)
    summary = json.loads(fidelity.stdout.strip().splitlines()[-1])
    # By default the 15 public cases and the 60 development cases with the reference's own limit.
    assert summary["all"]["median_horizon"] >= 250 and len(summary["horizons"]) == 75
    assert summary["all"]["cases_with_limit"] == 60

    (tmp_path / "spec.json").write_text(json.dumps(SPEC))
    _run([physlearn, "simulate", "spec.json", "--out", "frames.npy"], tmp_path, env)
    frames = np.load(tmp_path / "frames.npy")
    assert frames.shape == (5 + 5 * len(SPEC["actions"]), 22)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames.npy", "spec.json"]


def test_data_generate_takes_a_packaged_config_by_name(installed, tmp_path):
    bin_dir, env, _ = installed
    out = tmp_path / "train"
    args = ["data", "generate", "--config", "data/train", "--out", str(out), "--no-progress"]
    tiny = ["trials=2", "frames_per_trial=30", "trials_per_shard=2", "workers=1"]
    _run([str(bin_dir / "physlearn"), *args, *[a for t in tiny for a in ("--set", t)]], tmp_path, env)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["name"] == "train" and manifest["trials"] == 2 and manifest["frames_per_trial"] == 30
