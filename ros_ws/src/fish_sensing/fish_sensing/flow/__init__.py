"""Flow-field reconstruction from surface pressure modes (chapter 6).

``dataset``: the runs (lateral line and field, cached per run); ``modes``: surface and field DMD, mode
selection (§6.4.1), phase normalisation (§6.4.2), features; ``map``: the network of eq. 6.39 and its
training (§6.4.4); ``reconstruction``: eq. 6.42, its errors and figures. No rclpy here: the node is
``fish_sensing.nodes.flow_reconstructor``.
"""
