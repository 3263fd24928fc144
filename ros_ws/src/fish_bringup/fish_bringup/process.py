"""Run ROS executables as child processes, resolved through the ament index like `ros2 run`.

Each child's output lines are prefixed with its name. Children run in their own session (a
terminal's Ctrl-C reaches only the parent, which stops them in order) and get SIGTERM from the
kernel if the parent dies (PR_SET_PDEATHSIG), so that no process is left behind. Stopping
sends SIGINT, then SIGTERM, then SIGKILL, each after a grace period.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field

from fish_bringup.executables import resolve_executable

_PR_SET_PDEATHSIG = 1
try:  # looked up here, not in the child: between fork and exec only the call itself runs
    _prctl = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):  # not Linux
    _prctl = None


def _die_with_parent() -> None:  # runs in the child between fork and exec
    if _prctl is not None:
        _prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM))


@dataclass
class NodeProcess:
    """One executable of a package started as its own process."""

    name: str
    package: str
    executable: str
    ros_args: list[str] = field(default_factory=list)
    stream: object = None
    proc: subprocess.Popen | None = None
    arguments: list[str] = field(default_factory=list)
    env: dict | None = None
    _pump_thread: threading.Thread | None = None

    def command(self) -> list[str]:
        cmd = [str(resolve_executable(self.package, self.executable)), *self.arguments]
        if self.ros_args:
            cmd += ["--ros-args", *self.ros_args]
        return cmd

    def start(self) -> NodeProcess:
        env = None if self.env is None else {**os.environ, **self.env}
        self.proc = subprocess.Popen(
            self.command(),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
            start_new_session=True,
            preexec_fn=_die_with_parent,
            env={**(env or os.environ), "PYTHONUNBUFFERED": "1"},
        )
        self._pump_thread = threading.Thread(target=self._pump, daemon=True)
        self._pump_thread.start()
        return self

    def _pump(self) -> None:
        out = self.stream or sys.stdout
        for line in self.proc.stdout:
            out.write(f"[{self.name}] {line}")
            out.flush()

    @property
    def pid(self) -> int | None:
        return None if self.proc is None else self.proc.pid

    @property
    def returncode(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def signal(self, sig: int) -> None:
        """Send sig to the child's process group (its own session)."""
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, grace: float = 5.0) -> int:
        """Stop the process (SIGINT, then SIGTERM, then SIGKILL) and return its exit code."""
        return stop_all([self], grace)[self.name]

    def join_output(self, timeout: float = 2.0) -> None:
        if self._pump_thread is not None:
            self._pump_thread.join(timeout)


def stop_all(procs: list[NodeProcess], grace: float = 5.0) -> dict[str, int]:
    """Stop every process together: SIGINT, then SIGTERM, then SIGKILL after grace [s] each."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        alive = [p for p in procs if p.proc is not None and p.proc.poll() is None]
        if not alive:
            break
        for p in alive:
            p.signal(sig)
        deadline = time.monotonic() + grace
        for p in alive:
            try:
                p.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    codes = {}
    for p in procs:
        codes[p.name] = 0 if p.proc is None else p.proc.wait()
        p.join_output()
    return codes
