"""YAML graph configurations: which nodes to start, with which parameters and remappings.

```yaml
name: demo
nodes:
  - name: simulator             # label for log prefixes and reports
    package: fish_sim
    executable: simulator       # lib/<package>/<executable>, as `ros2 run` finds it
    parameters_file: sim.yaml   # optional; relative to this config file, /node: ros__parameters: form
    parameters: {real_time_factor: 10.0}   # optional, -p overrides applied after the file
    remappings: {torque_cmd: /fish/torque_cmd}
    node_name: simulator        # optional: rename the node (__node)
    namespace: /fish            # optional (__ns)
    required: true              # the graph stops when a required node dies (default true)
expect_topics: [/fish/kinematics, /clock]   # the graph is up once each has a publisher
record: {topics: []}            # optional recorder settings (empty list = every topic)
```
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml


class GraphConfigError(ValueError):
    """A graph configuration that cannot be used, with the reason."""


@dataclass
class NodeSpec:
    """One node of the graph."""

    name: str
    package: str
    executable: str
    parameters_file: Path | None = None
    parameters: dict = field(default_factory=dict)
    remappings: dict[str, str] = field(default_factory=dict)
    node_name: str | None = None
    namespace: str | None = None
    required: bool = True
    arguments: list[str] = field(default_factory=list)

    def ros_args(self) -> list[str]:
        """The ``--ros-args`` part of the command line (without the flag itself)."""
        args: list[str] = []
        if self.node_name:
            args += ["-r", f"__node:={self.node_name}"]
        if self.namespace:
            args += ["-r", f"__ns:={self.namespace}"]
        for src, dst in self.remappings.items():
            args += ["-r", f"{src}:={dst}"]
        if self.parameters_file is not None:
            args += ["--params-file", str(self.parameters_file)]
        for key, value in self.parameters.items():
            args += ["-p", f"{key}:={param_text(value)}"]
        return args

    def command_args(self) -> list[str]:
        """Arguments after the executable: plain arguments, then ``--ros-args ...``."""
        ros = self.ros_args()
        return [*self.arguments, *(["--ros-args", *ros] if ros else [])]


@dataclass
class GraphConfig:
    """A whole graph: its nodes, the topics that show it is up, recorder settings."""

    name: str
    nodes: list[NodeSpec]
    expect_topics: list[str] = field(default_factory=list)
    record: dict = field(default_factory=dict)
    source: Path | None = None

    def node(self, name: str) -> NodeSpec:
        for n in self.nodes:
            if n.name == name:
                return n
        raise KeyError(f"no node {name!r} in graph {self.name!r}; nodes: {[n.name for n in self.nodes]}")


def param_text(value) -> str:
    """A parameter value as the YAML text ``-p name:=value`` expects."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    if isinstance(value, float):
        return repr(value)
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


_NODE_KEYS = {
    "name",
    "package",
    "executable",
    "parameters_file",
    "parameters",
    "remappings",
    "node_name",
    "namespace",
    "required",
    "arguments",
}


def _resolve_file(text: str, base: Path) -> Path:
    """``pkg://<package>/<path>`` (package share) or a path relative to the config file."""
    if text.startswith("pkg://"):
        from ament_index_python.packages import get_package_share_directory

        pkg, _, rest = text[len("pkg://") :].partition("/")
        return Path(get_package_share_directory(pkg)) / rest
    path = Path(os.path.expandvars(text)).expanduser()
    return path if path.is_absolute() else base / path


def parse_graph(data: dict, base: Path = Path("."), name: str = "graph", check_files: bool = True) -> GraphConfig:
    """Validate a loaded YAML mapping into a GraphConfig (refuses with the reason)."""
    if not isinstance(data, dict):
        raise GraphConfigError(f"{name}: a graph config is a YAML mapping, got {type(data).__name__}")
    unknown = sorted(set(data) - {"name", "nodes", "expect_topics", "record", "description"})
    if unknown:
        raise GraphConfigError(f"{name}: unknown key(s) {unknown}")
    raw_nodes = data.get("nodes")
    if not isinstance(raw_nodes, list) or not raw_nodes:
        raise GraphConfigError(f"{name}: 'nodes' must be a non-empty list")
    nodes = []
    for i, raw in enumerate(raw_nodes):
        where = f"{name}: nodes[{i}]"
        if not isinstance(raw, dict):
            raise GraphConfigError(f"{where}: must be a mapping")
        bad = sorted(set(raw) - _NODE_KEYS)
        if bad:
            raise GraphConfigError(f"{where}: unknown key(s) {bad}")
        for key in ("package", "executable"):
            if not isinstance(raw.get(key), str) or not raw[key]:
                raise GraphConfigError(f"{where}: '{key}' is required")
        label = str(raw.get("name") or raw.get("node_name") or raw["executable"])
        pfile = None
        if raw.get("parameters_file"):
            pfile = _resolve_file(str(raw["parameters_file"]), base)
            if check_files and not pfile.is_file():
                raise GraphConfigError(f"{where} ({label}): parameters_file {pfile} does not exist")
        params = raw.get("parameters") or {}
        remaps = raw.get("remappings") or {}
        if not isinstance(params, dict) or not isinstance(remaps, dict):
            raise GraphConfigError(f"{where} ({label}): 'parameters' and 'remappings' must be mappings")
        args = raw.get("arguments") or []
        if not isinstance(args, list):
            raise GraphConfigError(f"{where} ({label}): 'arguments' must be a list")
        nodes.append(
            NodeSpec(
                name=label,
                package=raw["package"],
                executable=raw["executable"],
                parameters_file=pfile,
                parameters=dict(params),
                remappings={str(k): str(v) for k, v in remaps.items()},
                node_name=raw.get("node_name"),
                namespace=raw.get("namespace"),
                required=bool(raw.get("required", True)),
                arguments=[str(a) for a in args],
            )
        )
    labels = [n.name for n in nodes]
    dupes = sorted({x for x in labels if labels.count(x) > 1})
    if dupes:
        raise GraphConfigError(f"{name}: node names must be unique; repeated: {dupes}")
    topics = data.get("expect_topics") or []
    if not isinstance(topics, list) or not all(isinstance(t, str) and t.startswith("/") for t in topics):
        raise GraphConfigError(f"{name}: 'expect_topics' must be a list of absolute topic names")
    record = data.get("record") or {}
    if not isinstance(record, dict):
        raise GraphConfigError(f"{name}: 'record' must be a mapping")
    return GraphConfig(str(data.get("name", name)), nodes, list(topics), dict(record))


def _file_parameters(path: Path | None) -> dict:
    """Every node's ros__parameters of a parameter file, merged (an unreadable file gives {})."""
    if path is None or not path.is_file():
        return {}
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError:
        return {}
    merged: dict = {}
    for entry in data.values() if isinstance(data, dict) else ():
        if isinstance(entry, dict) and isinstance(entry.get("ros__parameters"), dict):
            merged.update(entry["ros__parameters"])
    return merged


def paused_simulators(config: GraphConfig) -> list[str]:
    """The ``pause`` services (std_srvs/SetBool) of the config's simulators that start paused.

    A simulator with ``start_paused: true`` (in its parameters or its parameter file) waits for
    ``pause`` with data=false; bring-up calls it once the graph is up, so the graph runs.
    """
    services = []
    for spec in config.nodes:
        if (spec.package, spec.executable) != ("fish_sim", "simulator"):
            continue
        value = {**_file_parameters(spec.parameters_file), **spec.parameters}.get("start_paused", False)
        if value is True or str(value).lower() == "true":
            namespace = (spec.namespace or "/fish").rstrip("/")
            services.append(f"{namespace if namespace.startswith('/') else '/' + namespace}/pause")
    return services


def find_config(name_or_path: str | os.PathLike) -> Path:
    """A config path, or the name of one in this package's config/ (``demo`` -> config/demo.yaml)."""
    p = Path(name_or_path)
    if p.is_file():
        return p
    candidates = [Path(__file__).resolve().parent.parent / "config" / f"{p.stem}.yaml"]
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            candidates.insert(0, Path(get_package_share_directory("fish_bringup")) / "config" / f"{p.stem}.yaml")
        except PackageNotFoundError:
            pass
    except ImportError:
        pass
    for c in candidates:
        if c.is_file():
            return c
    raise GraphConfigError(f"no graph config {name_or_path!r} (looked in {[str(c) for c in candidates]})")


def load_graph(name_or_path: str | os.PathLike, check_files: bool = True) -> GraphConfig:
    """Load and validate a graph config file (or a config of this package by name)."""
    path = find_config(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise GraphConfigError(f"{path}: not valid YAML: {err}") from None
    config = parse_graph(data, path.parent, path.stem, check_files)
    config.source = path
    return config
