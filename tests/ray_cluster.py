"""A Ray cluster of this machine for the tests: a head and a second node, each a
``ray start --block`` process of this Python's Ray, with one CPU each by default.

The cluster's processes are told apart from any other Ray on the machine by
their environment, which names the cluster's token file: Ray passes its
environment on to every process of a node, its workers and the Blender workers
they start. Stopping the cluster SIGKILLs exactly those (``ray stop`` would stop
every Ray process of the machine; Ray 2.60 drains a node for up to 30 s on
SIGTERM before it stops).

Each node has its own ``--temp-dir`` (Ray 2.60 takes one per node; a node
without one uses the head's). Ray advertises the machine's routable address even
when given 127.0.0.1 (`ray._private.services.resolve_ip_for_localhost`), and its
servers listen on every interface, so the cluster runs with token authentication,
a fresh token per cluster; a driver needs `RayCluster.env` in its environment.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pytest

__all__ = ["RayCluster", "command_line", "descendants", "processes_naming", "ray_cluster"]

START_TIMEOUT_S = 120.0
"""Generous: a node takes about 5 s to start on an idle two-core machine."""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _parents() -> dict[int, int]:
    """pid -> parent pid of every live process but zombies (Linux ``/proc``)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            with contextlib.suppress(OSError, ValueError, IndexError):
                stat = (entry / "stat").read_text()
                state, ppid = stat[stat.rindex(")") + 2 :].split()[:2]
                if state != "Z":
                    parents[int(entry.name)] = int(ppid)
    return parents


def descendants(pid: int) -> list[int]:
    """``pid`` and its live descendants (a process whose parent died is not one any more)."""
    children: dict[int, list[int]] = {}
    for child, parent in _parents().items():
        children.setdefault(parent, []).append(child)
    found, todo = [], [pid]
    while todo:
        p = todo.pop()
        found.append(p)
        todo.extend(children.get(p, []))
    return found


def command_line(pid: int) -> str:
    """The command line of ``pid`` (arguments joined by spaces; "" once it has gone)."""
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode().strip()
    except OSError:
        return ""


def processes_naming(text: str) -> list[int]:
    """The live processes whose command line contains ``text`` (e.g. a work folder)."""
    return [pid for pid in _parents() if pid != os.getpid() and text in command_line(pid)]


def _environment_has(pid: int, entry: bytes) -> bool:
    try:
        return entry in Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
    except OSError:
        return False


@dataclass
class RayCluster:
    """A running cluster: ``address`` to join, ``env`` a driver needs, one ``ray start``
    process per node (``nodes[0]`` the head)."""

    address: str
    env: dict[str, str]
    folder: Path
    nodes: list[subprocess.Popen[bytes]] = field(default_factory=list)

    def processes(self, node: int) -> list[int]:
        """The live processes of ``node``: its ``ray start`` and every descendant (Ray's
        processes, its workers, the Blender workers they started)."""
        return descendants(self.nodes[node].pid)

    def raylet(self, node: int) -> int:
        """The pid of ``node``'s raylet."""
        (pid,) = [p for p in self.processes(node) if "/raylet/raylet " in command_line(p)]
        return pid

    def members(self) -> list[int]:
        """Every live process of this cluster, wherever its parent went, but this one."""
        entry = f"RAY_AUTH_TOKEN_PATH={self.env['RAY_AUTH_TOKEN_PATH']}".encode()
        return [p for p in _parents() if p != os.getpid() and _environment_has(p, entry)]

    def stop(self) -> None:
        """SIGKILL every process of the cluster and wait until none is left."""
        deadline = time.monotonic() + 30
        while left := self.members():
            if time.monotonic() > deadline:
                raise RuntimeError(f"processes of the Ray cluster {self.address} are left: {left}")
            for pid in left:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            for node in self.nodes:
                with contextlib.suppress(subprocess.TimeoutExpired):
                    node.wait(timeout=0.05)  # reaped: a zombie is not a member


def _start(argv: list[str], env: dict[str, str], out: Path) -> subprocess.Popen[bytes]:
    with out.open("wb") as f:
        return subprocess.Popen(
            argv,
            env=env,
            stdout=f,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )


def _wait_started(proc: subprocess.Popen[bytes], out: Path) -> None:
    deadline = time.monotonic() + START_TIMEOUT_S
    while b"Ray runtime started." not in out.read_bytes():
        if proc.poll() is not None or time.monotonic() > deadline:
            text = out.read_text(errors="replace")[-3000:]
            raise RuntimeError(f"ray start did not start (status {proc.poll()}):\n{text}")
        time.sleep(0.05)


def _set_environ(env: Mapping[str, str | None]) -> None:
    """Set (None: unset) these variables and make this process's Ray read them again: Ray
    reads its authentication mode and token once per process and caches them (what Ray's
    own ``_enable_token_auth`` does when a local cluster turns token mode on)."""
    from ray._raylet import AuthenticationTokenLoader, Config

    for k, v in env.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v
    Config.initialize("")
    AuthenticationTokenLoader.instance().reset_cache()


@contextlib.contextmanager
def ray_cluster(folder: Path, cpus: tuple[int, ...] = (1, 1)) -> Iterator[RayCluster]:
    """A cluster of ``len(cpus)`` nodes with those CPUs, its files in ``folder``, joined
    by this process (``ray.init``) until every node is alive; killed at the end.

    Skips the test where Ray is not installed. Sets `RayCluster.env` in ``os.environ``
    while the cluster lives (Ray reads the token from there), restoring it afterwards.
    """
    ray = pytest.importorskip(
        "ray", reason="the Ray executor needs Ray: pip install 'mhbench[ray]' (or ray==2.60.0)"
    )
    ray_cli = Path(sys.executable).with_name("ray")
    port = _free_port()
    token = folder / "token"
    token.write_text(secrets.token_hex(32), encoding="utf-8")
    token.chmod(0o600)
    env = {"RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN_PATH": str(token)}
    cluster = RayCluster(f"127.0.0.1:{port}", env, folder)
    child_env = {**os.environ, **env, "RAY_USAGE_STATS_ENABLED": "0"}
    common = ["--block", "--num-gpus=0", "--min-worker-port=0", "--max-worker-port=0"]
    saved: dict[str, str | None] = {k: os.environ.get(k) for k in env}
    try:
        for n, ncpus in enumerate(cpus):
            where = (
                ["--head", f"--port={port}", "--include-dashboard=false"]
                if n == 0
                else [f"--address={cluster.address}"]
            )
            argv = [
                str(ray_cli),
                "start",
                *where,
                f"--num-cpus={ncpus}",
                f"--temp-dir={folder / f'n{n}'}",  # short: Unix socket paths have 107 bytes
                f"--dashboard-agent-listen-port={_free_port()}",
                *common,
            ]
            out = folder / f"node{n}.out"
            cluster.nodes.append(_start(argv, child_env, out))
            _wait_started(cluster.nodes[n], out)
        _set_environ(env)
        ray.init(address=cluster.address, log_to_driver=False)
        deadline = time.monotonic() + START_TIMEOUT_S
        while sum(node["Alive"] for node in ray.nodes()) < len(cpus):
            if time.monotonic() > deadline:
                raise RuntimeError(f"not every node of {cluster.address} came up: {ray.nodes()}")
            time.sleep(0.05)
        yield cluster
    finally:
        ray.shutdown()
        _set_environ(saved)
        cluster.stop()
