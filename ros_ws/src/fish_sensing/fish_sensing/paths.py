"""Where generated data live: relative dataset folders are taken from the repository root.

So a dataset command finds the same cache from any working directory (out/ is git-ignored).
"""

from __future__ import annotations

from pathlib import Path

#: The repository root (ros_ws/src/fish_sensing/fish_sensing/paths.py is four levels below it).
REPO_ROOT = Path(__file__).resolve().parents[4]


def data_path(path: str | Path) -> Path:
    """``path`` itself when absolute, else the same path under the repository root."""
    p = Path(path).expanduser()
    return p if p.is_absolute() else REPO_ROOT / p
