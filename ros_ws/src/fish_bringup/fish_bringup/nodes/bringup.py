"""`ros2run fish_bringup bringup <config>`: start a graph from a YAML config and watch it.

Each node runs as its own process (resolved like `ros2 run`), log lines prefixed with the
node's name. The command waits until the config's expect_topics have publishers, starts a
simulator that was started paused (its ``pause`` service, data=false), then runs
until SIGINT/SIGTERM, a --duration, or a required node dying (reported with its exit code,
and the command exits 1). Every process is stopped before it returns. ``--record DIR`` adds a
recorder to the graph, ``--foxglove [PORT]`` a Foxglove bridge (ws://127.0.0.1:8765 by default).
`compose()` builds the same graph's nodes in this process on an
executor, for tests.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import inspect
import signal
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import SetBool

from fish_bringup.bringup import Graph, GraphError
from fish_bringup.executables import ExecutableNotFound
from fish_bringup.graph_config import GraphConfig, GraphConfigError, NodeSpec, load_graph, paused_simulators


class GraphProbe:
    """A plain node that tells which topics have publishers (and recorder subscriptions)."""

    def __init__(self, context=None, name: str = "bringup_probe"):
        self.node = rclpy.create_node(name, context=context, start_parameter_services=False)

    def live_topics(self) -> set[str]:
        """Topics with at least one publisher (not counting this probe)."""
        return {t for t, _ in self.node.get_topic_names_and_types() if self.node.count_publishers(t) > 0}

    def subscribed_by(self, node_name: str, topics, use_sim_time: bool = False) -> bool:
        """True when node_name subscribes to every topic in topics.

        A node with use_sim_time holds a /clock subscription of its own clock's, so its recording of
        /clock is there only when it has two.
        """
        for t in topics:
            held = sum(i.node_name == node_name for i in self.node.get_subscriptions_info_by_topic(t))
            if held < (2 if use_sim_time and t == "/clock" else 1):
                return False
        return True

    def destroy(self) -> None:
        self.node.destroy_node()


def call_set_bool(node, client, data: bool, timeout: float = 5.0) -> bool:
    """Call a std_srvs/SetBool service, spinning node meanwhile; True when it answered success."""
    future = client.call_async(SetBool.Request(data=data))
    end = time.monotonic() + timeout
    while not future.done() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    return future.done() and future.result().success


def unpause(graph: Graph, probe: GraphProbe, services: list[str], timeout: float, step) -> None:
    """Start each paused simulator of the graph through its pause service (data=false)."""
    for name in services:
        client = probe.node.create_client(SetBool, name)
        graph.wait_until(client.service_is_ready, timeout, f"service {name}", step)
        if not call_set_bool(probe.node, client, False):
            raise GraphError(f"the simulator did not start: {name} (data=false) failed")
        graph.log(f"started the paused simulator ({name}, data=false)")
        probe.node.destroy_client(client)


def foxglove_spec(port: int = 8765, use_sim_time: bool = True, **params) -> NodeSpec:
    """A foxglove_bridge node for a graph: every topic on ws://127.0.0.1:port."""
    parameters = {"port": int(port), "use_sim_time": use_sim_time, **params}
    return NodeSpec(name="foxglove_bridge", package="fish_bringup", executable="foxglove_bridge", parameters=parameters)


def recorder_spec(output: str, topics: list[str] | None = None, use_sim_time: bool = True, **params) -> NodeSpec:
    """A recorder node for a graph: every topic (or a list) into the bag folder output."""
    parameters = {"output": str(output), "use_sim_time": use_sim_time, **params}
    if topics:
        parameters["topics"] = list(topics)
    return NodeSpec(name="recorder", package="fish_bringup", executable="recorder", parameters=parameters)


# --- composition in one process --------------------------------------------------------
def node_class(package: str, executable: str) -> type[Node]:
    """The Node subclass behind ``lib/<package>/<executable>`` (from its console-script entry point)."""
    for ep in importlib.metadata.entry_points(group="console_scripts", name=executable):
        module_name = ep.value.split(":")[0]
        if module_name.split(".")[0] != package:
            continue
        module = importlib.import_module(module_name)
        found = [
            obj
            for _, obj in inspect.getmembers(module, inspect.isclass)
            if issubclass(obj, Node) and obj is not Node and obj.__module__ == module.__name__
        ]
        if len(found) == 1:
            return found[0]
        raise LookupError(f"{module_name} defines {len(found)} Node classes; cannot compose {package}/{executable}")
    raise LookupError(f"no console script {executable!r} of package {package!r} (is the workspace built?)")


def compose(config: GraphConfig, context, executor) -> list[Node]:
    """Build every node of config in this process (same parameters and remappings) on executor."""
    nodes = []
    for spec in config.nodes:
        cls = node_class(spec.package, spec.executable)
        node = cls(context=context, cli_args=["--ros-args", *spec.ros_args()], use_global_arguments=False)
        executor.add_node(node)
        nodes.append(node)
    return nodes


# --- command line ----------------------------------------------------------------------
class _Stop(Exception):
    pass


def _raise_stop(signum, frame):
    raise _Stop(signal.Signals(signum).name)


def run_graph(
    config: GraphConfig,
    record: str | None,
    duration: float | None,
    timeout: float,
    grace: float = 5.0,
    foxglove: int | None = None,
) -> int:
    """Bring up, watch, and take down one graph; returns the process exit status."""
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    probe = GraphProbe()
    graph = Graph(config)
    status = 0
    old_term = signal.signal(signal.SIGTERM, _raise_stop)
    old_int = signal.signal(signal.SIGINT, _raise_stop)
    try:
        graph.start()
        if record:
            topics = config.record.get("topics") or None
            sim_time = "/clock" in config.expect_topics
            graph.add(recorder_spec(record, topics, use_sim_time=sim_time))
        if foxglove is not None:
            graph.add(foxglove_spec(foxglove, use_sim_time="/clock" in config.expect_topics))
        spin = lambda: rclpy.spin_once(probe.node, timeout_sec=0.05)  # noqa: E731
        graph.wait_for_topics(probe.live_topics, timeout=timeout, step=spin)
        if record:
            topics = config.record.get("topics") or config.expect_topics
            graph.wait_until(
                lambda: probe.subscribed_by("recorder", topics, use_sim_time=sim_time),
                timeout,
                "recorder subscriptions",
                spin,
            )
            graph.log(f"recording to {record}")
        # After the recorder: a run recorded from a paused start is recorded from t = 0.
        unpause(graph, probe, paused_simulators(config), timeout, spin)
        end = None if duration is None else time.monotonic() + duration
        while end is None or time.monotonic() < end:
            graph.check()
            spin()
    except _Stop as why:
        graph.log(f"{why}: stopping the graph")
    except GraphError as err:
        graph.log(f"error: {err}")
        status = 1
    except ExecutableNotFound as err:
        graph.log(f"error: {err}")
        status = 1
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        codes = graph.stop(grace)
        signal.signal(signal.SIGTERM, old_term)
        signal.signal(signal.SIGINT, old_int)
        probe.destroy()
        rclpy.try_shutdown()
    bad = {n: c for n, c in codes.items() if c not in (0, -signal.SIGINT, 130)}
    if bad and status == 0:
        status = 1
    return status


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="bringup", description=__doc__.splitlines()[0])
    parser.add_argument("config", help="a graph config file, or the name of one in fish_bringup/config")
    parser.add_argument("--record", metavar="DIR", help="also record the graph into the bag folder DIR")
    parser.add_argument(
        "--foxglove",
        type=int,
        nargs="?",
        const=8765,
        metavar="PORT",
        help="also start a Foxglove bridge on ws://127.0.0.1:PORT (default 8765)",
    )
    parser.add_argument("--duration", type=float, help="stop after this many wall seconds")
    parser.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the expected topics")
    parser.add_argument(
        "--check", action="store_true", help="validate the config and print the commands, start nothing"
    )
    args = parser.parse_args(sys.argv[1:] if argv is None else [a for a in argv])
    try:
        config = load_graph(args.config)
    except GraphConfigError as err:
        print(f"bringup: {err}", file=sys.stderr)
        return 2
    if args.check:
        for spec in config.nodes:
            print(f"{spec.name}: ros2 run {spec.package} {spec.executable} {' '.join(spec.command_args())}")
        return 0
    return run_graph(config, args.record, args.duration, args.timeout, foxglove=args.foxglove)


if __name__ == "__main__":
    sys.exit(main(rclpy.utilities.remove_ros_args(sys.argv)[1:]))
