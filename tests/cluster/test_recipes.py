"""The cluster recipes stay consistent with the package: the same torch bound and Ray version everywhere, the
launcher installs physlearn itself (so every dependency comes with pyproject's bounds), heads offer no CPUs, and
the RayJob's outputs go to the volume its head mounts. (The recipes themselves need a cloud to run; the same job
is run locally by test_job_submit.py and across two local nodes by test_data_two_nodes.py.)"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import yaml
from packaging.requirements import Requirement
from under_test import CHECKOUT, needs_checkout

from physlearn.config_files import CONFIG_DIR, resolve_config_path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the test extra brings tomli
    import tomli as tomllib

pytestmark = needs_checkout
CLUSTER = CHECKOUT / "cluster" if CHECKOUT is not None else None


def _requirements() -> dict[str, Requirement]:
    project = tomllib.loads((CHECKOUT / "pyproject.toml").read_text())["project"]
    return {r.name: r for r in map(Requirement, project["dependencies"])}


def _launcher() -> dict:
    return yaml.safe_load((CLUSTER / "ray-cluster.yaml").read_text())


def _rayjob() -> dict:
    return next(d for d in yaml.safe_load_all((CLUSTER / "rayjob.yaml").read_text()) if d["kind"] == "RayJob")


def _dockerfile() -> str:
    return (CLUSTER / "Dockerfile").read_text()


def _torch_bounds(text: str) -> set[str]:
    return {str(Requirement(m).specifier) for m in re.findall(r'"(torch[<>=!~][^"]*)"', text)}


def test_torch_is_installed_from_the_cpu_index_with_pyprojects_bound():
    bound = str(_requirements()["torch"].specifier)
    setup = "\n".join(_launcher()["setup_commands"])
    for text in (_dockerfile(), setup):
        assert _torch_bounds(text) == {bound}
        assert "--index-url https://download.pytorch.org/whl/cpu" in text


def test_one_ray_version_within_pyprojects_bound():
    docker = re.search(r"^ARG RAY_VERSION=(\S+)$", _dockerfile(), re.M).group(1)
    kuberay = _rayjob()["spec"]["rayClusterSpec"]["rayVersion"]
    launcher = re.search(r'"ray\[default\]==([^"]+)"', "\n".join(_launcher()["setup_commands"])).group(1)
    assert docker == kuberay == launcher
    assert _requirements()["ray"].specifier.contains(docker)


def test_the_launcher_and_the_image_install_the_package_itself():
    launcher = _launcher()
    (target,) = [remote for remote, local in launcher["file_mounts"].items() if local == "."]
    installs = [shlex.split(c) for c in launcher["setup_commands"] if " install " in c]
    assert any(cmd[-1] == target.replace("/home/ubuntu", "~") or cmd[-1] == target for cmd in installs)
    assert re.search(r"^RUN pip install --no-cache-dir \. ", _dockerfile(), re.M)


def test_heads_offer_no_cpus_to_tasks():
    launcher = _launcher()
    assert launcher["available_node_types"][launcher["head_node_type"]]["resources"]["CPU"] == 0
    assert any("--num-cpus=0" in c for c in launcher["head_start_ray_commands"])
    head = _rayjob()["spec"]["rayClusterSpec"]["headGroupSpec"]
    assert head["rayStartParams"]["num-cpus"] == "0"


def test_rayjob_writes_to_the_heads_volume_and_names_a_packaged_config():
    job = _rayjob()["spec"]
    args = shlex.split(job["entrypoint"])
    run_dir = next(a.split("=", 1)[1] for a in args if a.startswith("run_dir="))
    (mount,) = [
        m["mountPath"]
        for c in job["rayClusterSpec"]["headGroupSpec"]["template"]["spec"]["containers"]
        for m in c.get("volumeMounts", [])
    ]
    assert Path(run_dir).is_relative_to(mount)
    config = args[args.index("--config") + 1]
    assert Path(resolve_config_path(config)).parent == CONFIG_DIR
    images = {
        c["image"]
        for g in [job["rayClusterSpec"]["headGroupSpec"], *job["rayClusterSpec"]["workerGroupSpecs"]]
        for c in g["template"]["spec"]["containers"]
    }
    assert len(images) == 1 and images.pop() in _dockerfile()


def test_the_recipes_give_a_stopped_job_time_to_save():
    """``ray job stop`` kills a job 3 s after its SIGTERM unless RAY_JOB_STOP_WAIT_TIME_S says more; a Ray-mode catch
    pre-training took 17-25 s to write its last checkpoint and leave (issue 23, item 15)."""
    env = yaml.safe_load(_rayjob()["spec"]["runtimeEnvYAML"])["env_vars"]
    assert int(env["RAY_JOB_STOP_WAIT_TIME_S"]) >= 30
    launcher = (CLUSTER / "ray-cluster.yaml").read_text()
    assert re.search(r'"RAY_JOB_STOP_WAIT_TIME_S": "(\d+)"', launcher) and all(
        int(s) >= 30 for s in re.findall(r'"RAY_JOB_STOP_WAIT_TIME_S": "(\d+)"', launcher)
    )
