"""The six data cases of §4.1: which body and which of its angular velocities feed the classifier.

A run of the wake tunnel records, for its body case, named channels of angular velocity [rad/s]:
``head`` and ``tail`` for the pinned assembly (the two links on a free hinge), ``body`` for a
single rigid body (the fixed assembly, the head alone, the tail alone). A data case picks one body
case and one or two of its channels; with two channels the classifier gets two input branches
(§4.3, "a CNN is created for each of the two inputs").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DataCase:
    """One data case: the body case of the runs and the channels used, in input-branch order."""

    name: str
    body_case: str
    channels: tuple[str, ...]
    description: str

    @property
    def n_inputs(self) -> int:
        return len(self.channels)

    def select(self, channel_names, series: np.ndarray) -> np.ndarray:
        """The case's channels of series (n, len(channel_names)) as an (n, n_inputs) array."""
        series = np.asarray(series)
        names = tuple(channel_names)
        if series.ndim != 2 or series.shape[1] != len(names):
            raise ValueError(f"series must have shape (n, {len(names)}) for channels {names}, got {series.shape}")
        missing = [c for c in self.channels if c not in names]
        if missing:
            raise ValueError(f"data case {self.name} needs channels {list(self.channels)}, the run has {list(names)}")
        return series[:, [names.index(c) for c in self.channels]]


CASES: dict[str, DataCase] = {
    c.name: c
    for c in (
        DataCase("head", "pinned", ("head",), "coupled head: the head link of the pinned assembly"),
        DataCase("tail", "pinned", ("tail",), "coupled tail: the tail link of the pinned assembly"),
        DataCase("head_and_tail", "pinned", ("head", "tail"), "coupled head and tail, two input branches"),
        DataCase("fixed", "fixed", ("body",), "the fixed assembly (hinge locked)"),
        DataCase("head_alone", "head", ("body",), "the uncoupled head"),
        DataCase("tail_alone", "tail", ("body",), "the uncoupled tail"),
    )
}

CASE_NAMES: tuple[str, ...] = tuple(CASES)


def get(name: str) -> DataCase:
    """The data case called name; raises ValueError listing the known ones."""
    try:
        return CASES[name]
    except KeyError:
        raise ValueError(f"unknown data case {name!r}; choose one of {list(CASES)}") from None


def channels_of(body_case: str) -> tuple[str, ...]:
    """The channels a run of body_case records (see the module docstring)."""
    if body_case == "pinned":
        return ("head", "tail")
    if body_case in ("fixed", "head", "tail"):
        return ("body",)
    raise ValueError(f"unknown body case {body_case!r}; choose one of ['pinned', 'fixed', 'head', 'tail']")
