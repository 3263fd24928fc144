"""Obstacle localisation from the Koopman (DMD) modes of the lateral line (chapter 5).

``dataset``: the obstacle runs of §5.2.1 (training grid, validation and test positions), cached per run
and shipped, and the sampling function S of §5.4; ``estimators``: the four estimators of §5.4 (Time-CNN,
direct mode, mode kernel, spectral image), their training (§5.4.5) and loading. The DMD itself is
``fish_sensing.dmd`` (shared with chapter 6). No rclpy here: the node is ``fish_sensing.nodes.koopman_localizer``.
"""
