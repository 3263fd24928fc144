"""Bring a graph up as processes, watch it, and take it down with nothing left behind.

``Graph`` starts every node of a GraphConfig as its own process (resolved like `ros2 run`),
prefixes their log lines, waits until the expected topics have publishers (through a probe
function the caller provides, so this module needs no rclpy), reports a node that dies with
its exit code, and stops all of them on exit. fish_bringup.nodes.bringup adds the rclpy probe,
the CLI, and composition of the same graph in one process for tests.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from fish_bringup.graph_config import GraphConfig, NodeSpec
from fish_bringup.process import NodeProcess, stop_all


class GraphError(RuntimeError):
    """The graph did not come up, or a required node died."""


@dataclass(frozen=True)
class NodeExit:
    """A node whose process ended."""

    name: str
    code: int
    required: bool

    def describe(self) -> str:
        how = f"exit code {self.code}" if self.code >= 0 else f"signal {-self.code}"
        return f"node {self.name} exited with {how}"


class Graph:
    """The processes of one graph config. Use as a context manager, or start()/stop()."""

    def __init__(self, config: GraphConfig, stream=None, log=None):
        self.config = config
        self.stream = stream or sys.stdout
        self.log = log or (lambda text: print(f"[bringup] {text}", file=self.stream, flush=True))
        self.procs: dict[str, NodeProcess] = {}
        self.specs: dict[str, NodeSpec] = {n.name: n for n in config.nodes}
        self._reported: set[str] = set()
        self.exit_codes: dict[str, int] = {}

    def start(self) -> Graph:
        """Start every node; an executable that is not installed raises before anything starts."""
        planned = []
        for spec in self.config.nodes:
            proc = NodeProcess(
                spec.name,
                spec.package,
                spec.executable,
                spec.ros_args(),
                stream=self.stream,
                arguments=list(spec.arguments),
            )
            proc.command()  # resolve now: ExecutableNotFound before any process starts
            planned.append(proc)
        for proc in planned:
            proc.start()
            self.procs[proc.name] = proc
            self.log(f"started {proc.name} ({proc.package}/{proc.executable}, pid {proc.pid})")
        return self

    def add(self, spec: NodeSpec) -> NodeProcess:
        """Start one more node (e.g. a recorder) as part of this graph."""
        self.specs[spec.name] = spec
        proc = NodeProcess(
            spec.name, spec.package, spec.executable, spec.ros_args(), stream=self.stream, arguments=spec.arguments
        )
        proc.start()
        self.procs[spec.name] = proc
        self.log(f"started {proc.name} ({proc.package}/{proc.executable}, pid {proc.pid})")
        return proc

    @property
    def pids(self) -> dict[str, int]:
        return {name: p.pid for name, p in self.procs.items()}

    def poll(self) -> list[NodeExit]:
        """Nodes that ended since the last poll (each reported once)."""
        ended = []
        for name, proc in self.procs.items():
            code = proc.returncode
            if code is not None and name not in self._reported:
                self._reported.add(name)
                ended.append(NodeExit(name, code, self.specs[name].required))
                self.log(NodeExit(name, code, self.specs[name].required).describe())
        return ended

    def check(self) -> None:
        """Raise GraphError if a required node has died."""
        dead = [e for e in self.poll() if e.required]
        if dead:
            raise GraphError("; ".join(e.describe() for e in dead))
        for name in self._reported:
            if self.specs[name].required:
                raise GraphError(f"node {name} exited with exit code {self.procs[name].returncode}")

    def wait_until(self, ready: Callable[[], bool], timeout: float, what: str, step: Callable[[], None] = None):
        """Wait until ready() (calling step() meanwhile), watching for dead nodes."""
        deadline = time.monotonic() + timeout
        while True:
            self.check()
            if ready():
                return
            if time.monotonic() > deadline:
                raise GraphError(f"graph {self.config.name}: {what} not within {timeout:g} s")
            if step is not None:
                step()
            else:
                time.sleep(0.05)

    def wait_for_topics(
        self,
        live_topics: Callable[[], Iterable[str]],
        topics: Iterable[str] | None = None,
        timeout: float = 30.0,
        step: Callable[[], None] = None,
    ) -> None:
        """Wait until each expected topic has a publisher; live_topics() lists topics that do."""
        expected = set(self.config.expect_topics if topics is None else topics)
        missing: set[str] = set(expected)

        def ready() -> bool:
            nonlocal missing
            missing = expected - set(live_topics())
            return not missing

        try:
            self.wait_until(ready, timeout, "topics", step)
        except GraphError as err:
            if "not within" in str(err):
                raise GraphError(
                    f"graph {self.config.name}: no publisher on {sorted(missing)} after {timeout:g} s"
                ) from None
            raise
        self.log(f"graph {self.config.name} is up: {', '.join(sorted(expected)) or 'no topics expected'}")

    def stop(self, grace: float = 5.0) -> dict[str, int]:
        """Stop every process (SIGINT, SIGTERM, SIGKILL) and return the exit codes."""
        if self.procs:
            codes = stop_all(list(self.procs.values()), grace)
            self.exit_codes.update(codes)
            self.log("stopped: " + ", ".join(f"{n} exit code {c}" for n, c in codes.items()))
        return dict(self.exit_codes)

    def __enter__(self) -> Graph:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
