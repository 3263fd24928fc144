"""The Foxglove layout of the demo graph, built with the Foxglove SDK's layout types.

Left: a 3D panel in the fixed frame ``odom`` (top view) with the body outlines and wake
vortices (``markers``), the trail, the reference path, the pose and TF. Right, stacked: plots of
the forward speed u and the turning rate ω, of the torque command, of the lateral-line pressures
and of the pursuit errors (heading error θe, cross-track error). Plots use the header stamps,
so bags and live runs (sim time) line up. ``config/foxglove/demo_layout.json`` is this layout's
JSON (a test keeps them equal); regenerate it with ``python -m fish_bringup.foxglove_layout``.
"""

from __future__ import annotations

import json
import sys

import foxglove.layouts as fl

N_SENSORS = 10  # the swimmer's lateral line (fish_sim/config/swim.yaml)


def _series(path: str, label: str) -> fl.PlotSeries:
    return fl.PlotSeries(value=path, label=label, enabled=True, timestamp_method="headerStamp")


def _plot(title: str, series: list[fl.PlotSeries], y_label: str) -> fl.PlotPanel:
    config = fl.PlotConfig(paths=series, show_legend=True, legend_display="floating", y_axis_label=y_label)
    return fl.PlotPanel(title=title, config=config)


def demo_layout(ns: str = "/fish") -> fl.Layout:
    """The layout for the demo graph in namespace ns."""
    visible = fl.BaseRendererBaseSettings(visible=True)
    three_d = fl.ThreeDeePanel(
        title="Swimmer in odom",
        config=fl.ThreeDeeConfig(
            follow_tf="odom",
            fixed_frame="odom",
            follow_mode="follow-position",
            camera_state=fl.ThreeDeeCameraState(perspective=False, distance=12.0, phi=0.0, target=(0.0, 0.0, 0.0)),
            topics={
                f"{ns}/markers": fl.BaseRendererRosMarkerTopicSettings(visible=True),
                f"{ns}/trail": visible,
                f"{ns}/reference_path": visible,
                f"{ns}/pose": visible,
            },
            layers={
                "grid": fl.BaseRendererGridLayerSettings(
                    layer_id="foxglove.Grid", instance_id="grid", label="Grid", visible=True, frame_id="odom", size=40
                )
            },
        ),
    )
    plots = [
        _plot("Body velocities", [_series(f"{ns}/kinematics.u", "u [m/s]"), _series(f"{ns}/kinematics.omega", "ω [rad/s]")], ""),
        _plot("Torque command", [_series(f"{ns}/torque_cmd.torque", "torque [N m]")], "N m"),
        _plot(
            "Lateral line",
            [_series(f"{ns}/lateral_line.pressure[{i}]", f"p{i}") for i in range(N_SENSORS)],
            "Pa (absolute)",
        ),
        _plot(
            "Pursuit errors",
            [
                _series(f"{ns}/pursuit.heading_error", "θe [rad]"),
                _series(f"{ns}/pursuit.cross_track_error", "cross-track [m]"),
            ],
            "",
        ),
    ]
    right = fl.SplitContainer(direction="column", items=[fl.SplitItem(content=p) for p in plots])
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row", items=[fl.SplitItem(proportion=3, content=three_d), fl.SplitItem(proportion=2, content=right)]
        )
    )


def layout_json(layout: fl.Layout) -> str:
    """The layout as the indented JSON file that is shipped."""
    return json.dumps(json.loads(layout.to_json()), indent=2, ensure_ascii=False) + "\n"


def main() -> int:
    sys.stdout.write(layout_json(demo_layout()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
