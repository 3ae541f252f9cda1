"""Ray nodes of the cluster tests' own: started with ``ray start`` on free ports with their own temp dir and auth
token, and stopped by killing exactly their processes (found by that temp dir), never with ``ray stop``, which
would end every Ray runtime on the machine (the session's ``ray_session``, other people's jobs)."""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from under_test import CHECKOUT, TESTS_PARENT

#: Where the nodes and the CLI run: the checkout (``ray job submit --working-dir .`` uploads it), else the
#: directory that holds this copy of ``tests/``.
REPO = CHECKOUT if CHECKOUT is not None else TESTS_PARENT
BIN = Path(sys.executable).parent


def free_ports(count: int, taken: set[int]) -> list[int]:
    """``count`` distinct free ports, none of them in ``taken`` (which they join). All the probe sockets stay bound
    until every port is chosen: one at a time, the OS may hand out the same port twice, and ``ray start`` refuses
    a node whose components share a port (it did once in CI: node_manager and metrics_export both got 52603)."""
    probes: list[socket.socket] = []
    ports: list[int] = []
    try:
        while len(ports) < count:
            probe = socket.socket()
            probes.append(probe)
            probe.bind(("127.0.0.1", 0))
            port = probe.getsockname()[1]
            if port not in taken:
                ports.append(port)
                taken.add(port)
    finally:
        for probe in probes:
            probe.close()
    return ports


def ray_cli(*args: str, env: dict[str, str], timeout: float = 60, cwd: Path = REPO) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / "ray"), *args], capture_output=True, text=True, timeout=timeout, env=env, cwd=cwd)


NODE_PORT_OPTIONS = (
    "dashboard-agent-listen-port",
    "dashboard-agent-grpc-port",
    "runtime-env-agent-port",
    "metrics-export-port",
    "node-manager-port",
    "object-manager-port",
)
"""Every port a node would otherwise take by default (52365, 10001, ...): each gets a free one, so these nodes
never clash with another Ray runtime on the machine."""


@dataclass
class LocalCluster:
    """A head and any number of worker nodes on this machine; ``env`` reaches them (token, PATH, no RAY_ADDRESS)."""

    env: dict[str, str] = field(default_factory=dict)
    temp_dirs: list[str] = field(default_factory=list)
    gcs_port: int = 0
    dashboard_port: int = 0
    ports_given: set[int] = field(default_factory=set)
    node_dirs: list[Path] = field(default_factory=list)  # the working directories the worker nodes started in

    def __post_init__(self) -> None:
        env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_ADDRESS")}
        env["PATH"] = f"{BIN}:{env.get('PATH', '')}"
        # Ray >= 2.59 turns token authentication on for local clusters: give these nodes and their clients a
        # throw-away token of their own instead of whatever token file the machine holds.
        env["RAY_AUTH_MODE"] = "token"
        env["RAY_AUTH_TOKEN"] = secrets.token_hex(32)
        self.env = env

    @property
    def gcs_address(self) -> str:
        return f"127.0.0.1:{self.gcs_port}"

    @property
    def dashboard_address(self) -> str:
        return f"http://127.0.0.1:{self.dashboard_port}"

    def _temp_dir(self, prefix: str) -> str:
        temp = tempfile.mkdtemp(prefix=prefix, dir="/tmp")  # short: Ray's socket paths must stay under 108 bytes
        self.temp_dirs.append(temp)
        return temp

    def _node_port_args(self, *extra: str) -> tuple[list[int], list[str]]:
        """Free ports for ``extra`` (returned) and for every option in NODE_PORT_OPTIONS (as arguments), all
        distinct and distinct from the ports this cluster's other nodes were given."""
        ports = free_ports(len(extra) + len(NODE_PORT_OPTIONS), self.ports_given)
        options = [f"--{name}={port}" for name, port in zip(NODE_PORT_OPTIONS, ports[len(extra) :], strict=True)]
        return ports[: len(extra)], options

    def start_head(self, num_cpus: int) -> None:
        (self.gcs_port, self.dashboard_port, client_port), node_ports = self._node_port_args(
            "gcs", "dashboard", "client"
        )
        args = ["start", "--head", f"--num-cpus={num_cpus}", f"--port={self.gcs_port}", "--include-dashboard=true"]
        args += [
            f"--dashboard-port={self.dashboard_port}",
            "--dashboard-host=127.0.0.1",
            f"--ray-client-server-port={client_port}",
        ]
        self._start([*args, f"--temp-dir={self._temp_dir('rh')}", *node_ports])

    def add_node(self, num_cpus: int, cwd: Path = REPO) -> None:
        """A worker node; ``cwd`` is its working directory (a test can check that nothing was written there)."""
        _, node_ports = self._node_port_args()
        self.node_dirs.append(cwd)
        self._start(
            [
                "start",
                f"--address={self.gcs_address}",
                f"--num-cpus={num_cpus}",
                f"--temp-dir={self._temp_dir('rn')}",
                *node_ports,
            ],
            cwd,
        )

    def _start(self, args: list[str], cwd: Path = REPO) -> None:
        started = ray_cli(*args, "--disable-usage-stats", env=self.env, timeout=90, cwd=cwd)
        assert started.returncode == 0, started.stderr[-2000:]

    def pids(self) -> list[int]:
        """Processes of these nodes: their command lines name one of the nodes' temp dirs."""
        pids = []
        for proc in Path("/proc").iterdir():
            if not proc.name.isdigit() or int(proc.name) == os.getpid():
                continue
            try:
                cmdline = (proc / "cmdline").read_bytes().decode(errors="replace")
            except OSError:
                continue
            if any(temp in cmdline for temp in self.temp_dirs):
                pids.append(int(proc.name))
        return pids

    def processes(self) -> set[int]:
        """These nodes' processes and every child of their raylets (the agents, each job's workers): a test that
        leaves a worker running, or takes a node down, changes this set."""
        nodes = set(self.pids())
        children = set()
        for proc in Path("/proc").iterdir():
            try:
                # the parent pid is the second field after the command name (which may hold spaces, so split at ")")
                parent = int((proc / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
            if parent in nodes:
                children.add(int(proc.name))
        return nodes | children

    def stop(self) -> None:
        """Stop only these nodes' processes (SIGTERM, then SIGKILL), and remove their temp dirs."""
        for sig in (signal.SIGTERM, signal.SIGKILL, signal.SIGKILL):
            for pid in self.pids():
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.time() + 5
            while self.pids() and time.time() < deadline:
                time.sleep(0.2)
            if not self.pids():
                break
        for temp in self.temp_dirs:
            shutil.rmtree(temp, ignore_errors=True)
