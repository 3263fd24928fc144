"""The reaction-wheel actuator as the drivers see it: hold, limit and time out commands.

The last accepted command is held; a non-finite command is refused and counted; a command
older than the timeout falls back to zero torque (the robot must not spin on a dead link);
commands beyond the actuator limit are clamped and counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class TorqueStats:
    accepted: int = 0
    refused_non_finite: int = 0
    clamped: int = 0
    timeouts: int = 0


class TorqueInput:
    """Holds the latest torque command [N m] with a limit [N m] and a timeout [s]."""

    def __init__(self, limit: float, timeout: float):
        self.limit = float(limit)
        self.timeout = float(timeout)
        self.stats = TorqueStats()
        self._torque = 0.0
        self._stamp: float | None = None
        self._timed_out = False

    def command(self, torque: float, now: float) -> str | None:
        """Take a command received at time now [s]. Returns why it was refused, or None."""
        if not math.isfinite(torque):
            self.stats.refused_non_finite += 1
            return f"refused non-finite torque command {torque!r}; holding {self._torque:g} N m"
        if abs(torque) > self.limit:
            self.stats.clamped += 1
            torque = math.copysign(self.limit, torque)
        self.stats.accepted += 1
        self._torque = float(torque)
        self._stamp = now
        self._timed_out = False
        return None

    def torque(self, now: float) -> float:
        """Torque to apply at time now [s]: the held command, or zero once it is stale."""
        if self._stamp is None:
            return 0.0
        if now - self._stamp > self.timeout:
            if not self._timed_out:
                self.stats.timeouts += 1
                self._timed_out = True
            return 0.0
        return self._torque

    @property
    def timed_out(self) -> bool:
        return self._timed_out

    def reset(self) -> None:
        self._torque = 0.0
        self._stamp = None
        self._timed_out = False
