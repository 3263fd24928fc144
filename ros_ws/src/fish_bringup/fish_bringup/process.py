"""Run ROS executables as child processes, resolved through the ament index like `ros2 run`.

Each child's output lines are prefixed with its name; stopping sends SIGINT, then SIGTERM,
then SIGKILL, each after a grace period, so that no process is left behind.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
from dataclasses import dataclass, field

from fish_bringup.executables import resolve_executable


@dataclass
class NodeProcess:
    """One executable of a package started as its own process."""

    name: str
    package: str
    executable: str
    ros_args: list[str] = field(default_factory=list)
    stream: object = None
    proc: subprocess.Popen | None = None

    def start(self) -> NodeProcess:
        path = resolve_executable(self.package, self.executable)
        cmd = [str(path)]
        if self.ros_args:
            cmd += ["--ros-args", *self.ros_args]
        self.proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1, start_new_session=True
        )
        threading.Thread(target=self._pump, daemon=True).start()
        return self

    def _pump(self) -> None:
        out = self.stream or sys.stdout
        for line in self.proc.stdout:
            out.write(f"[{self.name}] {line}")
            out.flush()

    @property
    def returncode(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def stop(self, grace: float = 5.0) -> int:
        """Stop the process (SIGINT, then SIGTERM, then SIGKILL) and return its exit code."""
        if self.proc is None:
            return 0
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if self.proc.poll() is not None:
                break
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                continue
        return self.proc.wait()
