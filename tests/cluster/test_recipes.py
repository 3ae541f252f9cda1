"""The cluster recipes stay consistent with the package: the same torch bound and Ray version everywhere, the
launcher installs physlearn itself (so every dependency comes with pyproject's bounds), heads offer no CPUs, the
RayJobs' outputs go to the volume their head mounts, and the comparison's recipes (KubeRay and the launcher's
``cluster/compare.sh``) run a command the CLI accepts with a config that loads, spread its units over more CPUs
than one node has, and fetch the run directory they write. (The recipes themselves need a cloud to run; the same job
is run locally by test_job_submit.py and across two local nodes by test_data_two_nodes.py.)"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement
from under_test import CHECKOUT, needs_checkout

from physlearn.cli.main import build_parser
from physlearn.config import load_config
from physlearn.config_files import CONFIG_DIR, resolve_config_path
from physlearn.experiments.config import CompareConfig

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


def _manifest(name: str, kind: str) -> dict:
    return next(d for d in yaml.safe_load_all((CLUSTER / name).read_text()) if d["kind"] == kind)


def _rayjob(name: str = "rayjob.yaml") -> dict:
    return _manifest(name, "RayJob")


#: The RayJob manifests; each must hold to the rules every RayJob test checks.
RAYJOBS = ["rayjob.yaml", "rayjob-compare.yaml"]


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
    kuberay = {_rayjob(name)["spec"]["rayClusterSpec"]["rayVersion"] for name in RAYJOBS}
    launcher = re.search(r'"ray\[default\]==([^"]+)"', "\n".join(_launcher()["setup_commands"])).group(1)
    assert kuberay == {docker} and docker == launcher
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
    for name in RAYJOBS:
        head = _rayjob(name)["spec"]["rayClusterSpec"]["headGroupSpec"]
        assert head["rayStartParams"]["num-cpus"] == "0", name


def _head_mount(job: dict) -> str:
    (mount,) = [
        m["mountPath"]
        for c in job["rayClusterSpec"]["headGroupSpec"]["template"]["spec"]["containers"]
        for m in c.get("volumeMounts", [])
    ]
    return mount


@pytest.mark.parametrize("name", RAYJOBS)
def test_rayjob_writes_to_the_heads_volume_and_names_a_packaged_config(name):
    job = _rayjob(name)["spec"]
    args = shlex.split(job["entrypoint"])
    run_dir = next(a.split("=", 1)[1] for a in args if a.startswith("run_dir="))
    assert Path(run_dir).is_relative_to(_head_mount(job))
    config = args[args.index("--config") + 1]
    assert Path(resolve_config_path(config)).parent == CONFIG_DIR
    images = {
        c["image"]
        for g in [job["rayClusterSpec"]["headGroupSpec"], *job["rayClusterSpec"]["workerGroupSpecs"]]
        for c in g["template"]["spec"]["containers"]
    }
    assert len(images) == 1 and images.pop() in _dockerfile()


def _compare_config(words: list[str]) -> CompareConfig:
    """The comparison a recipe's command would run: ``python -m physlearn experiment compare ...`` parsed by the
    CLI's own parser (so a misspelt command or option fails here) and its config loaded with its ``--set`` options
    (so an unknown key or an out-of-range value fails here)."""
    assert words[:3] == ["python", "-m", "physlearn"], words
    args = build_parser().parse_args(words[3:])
    assert (args.command, args.experiment_command) == ("experiment", "compare")
    return load_config(CompareConfig, args.config, args.overrides)


def _cpus_per_node(group: dict) -> int:
    return int(group["rayStartParams"]["num-cpus"])


def test_compare_rayjob_spreads_its_units_over_the_workers():
    job = _rayjob("rayjob-compare.yaml")["spec"]
    config = _compare_config(shlex.split(job["entrypoint"]))
    assert Path(config.run_dir).is_relative_to(_head_mount(job))
    assert config.parallel_units > 1 and not config.serial  # units are Ray tasks, not this process's
    workers = job["rayClusterSpec"]["workerGroupSpecs"]
    # more units at once than one pod has CPUs, so they are spread; and the group at its size runs them all at once
    assert config.parallel_units > max(_cpus_per_node(g) for g in workers)
    assert sum(g["replicas"] * _cpus_per_node(g) for g in workers) >= config.parallel_units
    for group in workers:  # Ray's CPUs are the pod's: no unit waits on a CPU the pod was not given
        (container,) = group["template"]["spec"]["containers"]
        assert int(container["resources"]["requests"]["cpu"]) == _cpus_per_node(group)


def test_the_fetch_pod_mounts_the_volume_the_compare_job_writes():
    claim = _manifest("rayjob-compare.yaml", "PersistentVolumeClaim")["metadata"]["name"]
    job = _rayjob("rayjob-compare.yaml")["spec"]
    head = job["rayClusterSpec"]["headGroupSpec"]["template"]["spec"]
    assert [v["persistentVolumeClaim"]["claimName"] for v in head["volumes"]] == [claim]
    pod = _manifest("fetch-results.yaml", "Pod")["spec"]
    assert [v["persistentVolumeClaim"]["claimName"] for v in pod["volumes"]] == [claim]
    (container,) = pod["containers"]
    assert [m["mountPath"] for m in container["volumeMounts"]] == [_head_mount(job)]


def _script_command(text: str, start: str, defaults: dict[str, str]) -> list[str]:
    """The words of the script's command line that begins with ``start`` (continuation lines joined), with its
    variables at their defaults and the optional extra ``--set`` options left out."""
    joined = text.replace("\\\n", " ")
    (line,) = [line.strip() for line in joined.splitlines() if line.strip().startswith(start)]
    line = line.replace('"${extra[@]}"', "")
    line = re.sub(r"\$\{?(\w+)\}?", lambda m: defaults[m.group(1)], line)
    return shlex.split(line)


def test_launcher_recipe_submits_the_comparison_and_fetches_its_run_directory():
    text = (CLUSTER / "compare.sh").read_text()
    defaults = dict(re.findall(r"^(\w+)=\$\{\1:-(.*)\}$", text, re.M))
    defaults["EXCLUDES"] = "{}"
    submit = _script_command(text, "ray job submit", defaults)
    assert submit[submit.index("--working-dir") + 1] == "."
    config = _compare_config(submit[submit.index("--") + 1 :])
    launcher = _launcher()
    assert (CHECKOUT / defaults["CLUSTER"]).resolve() == (CLUSTER / "ray-cluster.yaml").resolve()
    # STORAGE is the directory the launcher's nodes make for outputs, and the run directory is inside it
    assert any(f"mkdir -p {defaults['STORAGE']}" in c for c in launcher["setup_commands"])
    assert Path(config.run_dir).is_relative_to(defaults["STORAGE"])
    workers = launcher["available_node_types"]["cpu_worker"]
    assert workers["resources"]["CPU"] < config.parallel_units <= workers["max_workers"] * workers["resources"]["CPU"]
    rsync = _script_command(text, "ray rsync-down", defaults)
    assert rsync[2] == defaults["CLUSTER"] and rsync[3].rstrip("/") == config.run_dir


def test_the_recipes_give_a_stopped_job_time_to_save():
    """``ray job stop`` kills a job 3 s after its SIGTERM unless RAY_JOB_STOP_WAIT_TIME_S says more; a Ray-mode catch
    pre-training took 17-25 s to write its last checkpoint and leave (issue 23, item 15)."""
    for name in RAYJOBS:
        env = yaml.safe_load(_rayjob(name)["spec"]["runtimeEnvYAML"])["env_vars"]
        assert int(env["RAY_JOB_STOP_WAIT_TIME_S"]) >= 30, name
    assert '"RAY_JOB_STOP_WAIT_TIME_S": "60"' in (CLUSTER / "compare.sh").read_text()
    launcher = (CLUSTER / "ray-cluster.yaml").read_text()
    assert re.search(r'"RAY_JOB_STOP_WAIT_TIME_S": "(\d+)"', launcher) and all(
        int(s) >= 30 for s in re.findall(r'"RAY_JOB_STOP_WAIT_TIME_S": "(\d+)"', launcher)
    )
