"""`ros2cli`: ros2cli's introspection verbs for the wheel environment, which has no `ros2` command.

    ros2cli topic list [-t]            ros2cli node list
    ros2cli topic echo TOPIC [--once]  ros2cli param list [NODE]
    ros2cli topic hz TOPIC             ros2cli param get NODE NAME
                                       ros2cli param set NODE NAME VALUE
    ros2cli service call NAME TYPE [YAML]

Output has ros2cli's shapes (fish_bringup.cli_format, fish_bringup.msg_yaml); this module only
gathers the data with rclpy. On a system ROS install use `ros2` itself.
"""

from __future__ import annotations

import argparse
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from fish_bringup import cli_format as fmt
from fish_bringup.msg_yaml import echo_text, fill_from_yaml, message_type
from fish_bringup.nodes.ros_types import message_class, qos_profile, qos_spec
from fish_bringup.qos import subscription_qos_for

DISCOVERY_S = 1.0  # how long a verb looks at the graph before answering, as ros2cli's daemon-less mode


class CliError(Exception):
    """A verb that cannot be answered; the message says why (exit status 1)."""


def _spin_for(node: Node, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)


def _spin_until(node: Node, done, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while not done() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)
    return bool(done())


def _discover(node: Node, timeout: float) -> None:
    """Look at the graph for DISCOVERY_S, longer (up to timeout) while no other node is seen yet."""
    _spin_for(node, DISCOVERY_S)
    if not _nodes(node) and _spin_until(node, lambda: bool(_nodes(node)), timeout):
        _spin_for(node, 0.5)  # the first node seen: give its topics and peers a moment to arrive


def _hidden(name: str) -> bool:
    """Hidden names (a part starting with '_'), which ros2cli leaves out by default."""
    return any(part.startswith("_") for part in name.split("/"))


def _nodes(node: Node) -> list[tuple[str, str]]:
    """(name, namespace) of the graph's nodes, without hidden ones (this CLI's own among them)."""
    return [(n, ns) for n, ns in node.get_node_names_and_namespaces() if not _hidden(f"{ns.rstrip('/')}/{n}")]


# --- topic ---------------------------------------------------------------------------------
def topic_list(node: Node, args) -> None:
    _discover(node, args.timeout)
    topics = [(t, types) for t, types in node.get_topic_names_and_types() if not _hidden(t)]
    print("\n".join(fmt.topic_lines(topics, args.show_types)))


def _subscribe(node: Node, topic: str, callback, timeout: float, raw: bool = False):
    """A subscription matching the topic's publishers, once one is seen (CliError after timeout)."""
    if not _spin_until(node, lambda: node.count_publishers(topic) > 0, timeout):
        raise CliError(f"no publisher on {topic} after {timeout:g} s")
    types = dict(node.get_topic_names_and_types())[topic]
    offers = [qos_spec(i.qos_profile) for i in node.get_publishers_info_by_topic(topic)]
    qos = qos_profile(subscription_qos_for(offers, depth=100))
    return node.create_subscription(message_class(types[0]), topic, callback, qos, raw=raw)


def topic_echo(node: Node, args) -> None:
    got = []

    def on_message(msg):
        got.append(msg)
        sys.stdout.write(echo_text(msg))
        sys.stdout.flush()

    _subscribe(node, args.topic, on_message, args.timeout)
    end = None if args.duration is None else time.monotonic() + args.duration
    while not (args.once and got) and (end is None or time.monotonic() < end):
        rclpy.spin_once(node, timeout_sec=0.05)
    if args.once and not got:
        raise CliError(f"no message on {args.topic}")


def topic_hz(node: Node, args) -> None:
    window = fmt.RateWindow(args.window)
    _subscribe(node, args.topic, lambda _: window.add(time.monotonic()), args.timeout, raw=True)
    end = None if args.duration is None else time.monotonic() + args.duration
    next_report = time.monotonic() + 1.0
    while end is None or time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)
        if time.monotonic() >= next_report:
            next_report += 1.0
            text = window.text()
            if text is not None:
                print(text, flush=True)


# --- node ----------------------------------------------------------------------------------
def node_list(node: Node, args) -> None:
    _discover(node, args.timeout)
    print("\n".join(fmt.node_lines(_nodes(node))))


# --- param ---------------------------------------------------------------------------------
def _absolute(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def _client(node: Node, target: str, timeout: float) -> AsyncParameterClient:
    client = AsyncParameterClient(node, _absolute(target))
    if not _spin_until(node, client.services_are_ready, timeout):
        raise CliError(f"Node not found: {_absolute(target)} (no parameter services after {timeout:g} s)")
    return client


def _wait(node: Node, future, timeout: float, what: str):
    if not _spin_until(node, future.done, timeout):
        raise CliError(f"{what}: no answer within {timeout:g} s")
    return future.result()


def param_list(node: Node, args) -> None:
    if args.node:
        targets = [_absolute(args.node)]
    else:
        _discover(node, args.timeout)
        targets = fmt.node_lines(_nodes(node))
    lines = []
    for target in targets:
        try:
            client = _client(node, target, args.timeout)
        except CliError:
            if args.node:
                raise
            continue  # a node without parameter services
        result = _wait(node, client.list_parameters(), args.timeout, f"list_parameters of {target}")
        lines += fmt.param_list_lines(result.result.names, None if args.node else target)
    print("\n".join(lines))


def param_get(node: Node, args) -> None:
    client = _client(node, args.node, args.timeout)
    result = _wait(node, client.get_parameters([args.name]), args.timeout, f"get_parameters of {args.node}")
    value = Parameter.from_parameter_msg(_named(args.name, result.values[0])).value if result.values else None
    print(fmt.value_text(value))


def _named(name, value_msg):
    from rcl_interfaces.msg import Parameter as ParameterMsg

    return ParameterMsg(name=name, value=value_msg)


def param_set(node: Node, args) -> None:
    client = _client(node, args.node, args.timeout)
    value = fmt.value_from_text(args.value)
    try:
        param = Parameter(args.name, value=value)
    except TypeError as err:
        raise CliError(f"cannot set {args.name} to {args.value!r}: {err}") from None
    result = _wait(node, client.set_parameters([param]), args.timeout, f"set_parameters of {args.node}")
    r = result.results[0]
    print(fmt.set_result_text(r.successful, r.reason))
    if not r.successful:
        raise SystemExit(1)


# --- service -------------------------------------------------------------------------------
def service_call(node: Node, args) -> None:
    try:
        srv = message_type(args.type, "srv")
        request = fill_from_yaml(srv.Request(), args.values)
    except ValueError as err:
        raise CliError(str(err)) from None
    client = node.create_client(srv, args.name)
    if not _spin_until(node, client.service_is_ready, args.timeout):
        raise CliError(f"service {args.name} not available after {args.timeout:g} s")
    response = _wait(node, client.call_async(request), args.timeout, f"service {args.name}")
    sys.stdout.write(fmt.service_call_text(request, response))


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ros2cli", description=__doc__.splitlines()[0])
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for a publisher, node or service")
    verbs = p.add_subparsers(dest="command", required=True)

    topic = verbs.add_parser("topic", help="topics").add_subparsers(dest="verb", required=True)
    t = topic.add_parser("list", help="topics of the graph")
    t.add_argument("-t", "--show-types", action="store_true", help="also print each topic's type")
    t.set_defaults(run=topic_list)
    t = topic.add_parser("echo", help="print a topic's messages as YAML")
    t.add_argument("topic")
    t.add_argument("--once", action="store_true", help="print one message and exit")
    t.add_argument("--duration", type=float, help="stop after this many seconds")
    t.set_defaults(run=topic_echo)
    t = topic.add_parser("hz", help="print a topic's receive rate once a second")
    t.add_argument("topic")
    t.add_argument("-w", "--window", type=int, default=10000, help="messages the statistics cover")
    t.add_argument("--duration", type=float, help="stop after this many seconds")
    t.set_defaults(run=topic_hz)

    node = verbs.add_parser("node", help="nodes").add_subparsers(dest="verb", required=True)
    node.add_parser("list", help="nodes of the graph").set_defaults(run=node_list)

    param = verbs.add_parser("param", help="parameters").add_subparsers(dest="verb", required=True)
    t = param.add_parser("list", help="parameter names of a node (or of every node)")
    t.add_argument("node", nargs="?")
    t.set_defaults(run=param_list)
    t = param.add_parser("get", help="a parameter's value")
    t.add_argument("node")
    t.add_argument("name")
    t.set_defaults(run=param_get)
    t = param.add_parser("set", help="set a parameter (VALUE typed as YAML)")
    t.add_argument("node")
    t.add_argument("name")
    t.add_argument("value")
    t.set_defaults(run=param_set)

    service = verbs.add_parser("service", help="services").add_subparsers(dest="verb", required=True)
    t = service.add_parser("call", help="call a service")
    t.add_argument("name")
    t.add_argument("type", help="pkg/srv/Type")
    t.add_argument("values", nargs="?", default="", help="the request as YAML, e.g. '{data: false}'")
    t.set_defaults(run=service_call)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    rclpy.init()
    node = rclpy.create_node(f"_ros2cli_{time.monotonic_ns() % 10**8}", start_parameter_services=False)
    try:
        args.run(node, args)
        return 0
    except CliError as err:
        print(f"ros2cli: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
