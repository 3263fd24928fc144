"""Shipped datasets: compressed .npz files with their <name>.manifest.json (see fish_sensing.data.artifact).

Built from a per-run cache by ``python -m fish_sensing.wake_dataset ... --ship`` and
``python -m fish_sensing.obstacle_dataset --ship``; read by ``wake_dataset.dataset`` and
``obstacle_dataset.dataset``, which verify each file's sha256 against its manifest.
"""
