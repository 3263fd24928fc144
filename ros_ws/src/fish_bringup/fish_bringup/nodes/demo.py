"""`make demo`: the sleigh simulator and the open-loop gait, 30 s of simulated time.

Starts both nodes as processes (resolved like `ros2 run`), watches ``/fish/kinematics`` from
here, then prints the mean speed and writes a trajectory PNG.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data
from std_srvs.srv import SetBool

from fish_bringup.process import NodeProcess
from fish_msgs.msg import BodyKinematics


def _plot(track: np.ndarray, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, x, y, u, omega = track.T
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.5))
    ax0.plot(x, y, "k-", lw=1.2)
    ax0.plot(x[0], y[0], "go", label="start")
    ax0.plot(x[-1], y[-1], "rs", label="end")
    ax0.set(xlabel="x [m]", ylabel="y [m]", title="Sleigh trajectory (odom frame)")
    ax0.axis("equal")
    ax0.legend()
    ax1.plot(u, omega, "b-", lw=0.8)
    ax1.set(xlabel="u [m/s]", ylabel="ω [rad/s]", title="Reduced velocity space")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=30.0, help="simulated seconds to run")
    parser.add_argument("--real-time-factor", type=float, default=10.0)
    parser.add_argument("--out", type=Path, default=Path("out/demo"))
    args = parser.parse_args(argv)

    nodes = [
        NodeProcess(
            "simulator",
            "fish_sim",
            "simulator",
            ["-p", f"real_time_factor:={args.real_time_factor}", "-p", "start_paused:=true"],
        ),
        # tau = cos t rather than sin t: from rest, sin t leaves a mean yaw rate that the weak
        # rotational damping of the low-speed surrogate takes minutes to remove (the body
        # circles); cos t starts the gait with zero mean yaw rate, so the mean path is straight.
        NodeProcess(
            "gait",
            "fish_sim",
            "gait",
            ["-p", "use_sim_time:=true", "-p", "amplitude:=1.0", "-p", f"phase:={np.pi / 2}"],
        ),
    ]
    rclpy.init()
    node = rclpy.create_node("demo_monitor")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    samples: list[tuple[float, ...]] = []

    def on_kinematics(msg: BodyKinematics) -> None:
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        samples.append((t, msg.x, msg.y, msg.u, msg.omega))

    node.create_subscription(BodyKinematics, "/fish/kinematics", on_kinematics, qos_profile_sensor_data)
    codes = {}
    try:
        for n in nodes:
            n.start()
        # Start the clock only once the gait is connected, so the gait starts at t = 0.
        pause = node.create_client(SetBool, "/fish/pause")
        ready = time.monotonic() + 30.0
        while not (pause.service_is_ready() and node.count_publishers("/fish/torque_cmd") > 0):
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() > ready:
                print("demo: the simulator or the gait did not come up within 30 s", file=sys.stderr)
                return 1
        future = pause.call_async(SetBool.Request(data=False))
        executor.spin_until_future_complete(future, timeout_sec=5.0)
        wall_limit = time.monotonic() + 60.0 + 2.0 * args.duration / args.real_time_factor
        while not samples or samples[-1][0] < args.duration:
            executor.spin_once(timeout_sec=0.05)
            dead = [n.name for n in nodes if n.returncode is not None]
            if dead or time.monotonic() > wall_limit:
                print(f"demo: {'node(s) died: ' + ', '.join(dead) if dead else 'timed out'}", file=sys.stderr)
                return 1
    except KeyboardInterrupt:
        return 130
    finally:
        for n in nodes:
            codes[n.name] = n.stop()
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()

    track = np.array(samples)
    half = track[:, 0] >= args.duration / 2  # after the start-up transient
    dist = float(np.hypot(*(track[-1, 1:3] - track[half][0, 1:3])))
    png = args.out / "trajectory.png"
    _plot(track, png)
    print("demo summary")
    print(f"  simulated time       {track[-1, 0]:.1f} s ({len(track)} kinematics messages)")
    print(f"  mean forward speed u {track[half, 3].mean():.4f} m/s (second half)")
    print(f"  mean path speed      {dist / (track[-1, 0] - track[half][0, 0]):.4f} m/s (second half)")
    print(f"  node exit codes      {codes}")
    print(f"  trajectory plot      {png}")
    return 0 if all(c == 0 for c in codes.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
