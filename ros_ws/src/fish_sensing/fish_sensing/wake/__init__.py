"""Wake classification from the body's kinematics (chapter 4).

``cases``: the six data cases of §4.1 (which body case, which channels); ``window``: the node's sliding
window of angular velocities; ``dataset``: the wake_tunnel runs (A × T × u∞ × D), cached per run and
shipped, and their windows (§4.2-4.3); ``classifier``: the convolutional networks of §4.3, their
training (best of K restarts) and shipping. No rclpy here: the node is ``fish_sensing.nodes.wake_classifier``.
"""
