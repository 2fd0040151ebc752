"""Write docs/foxglove/ehgrn-layout.json: the Foxglove layout for a run's log or live view.

    python tools/foxglove_layout.py [--out FILE]

Panel configurations come from the Foxglove SDK's layout types (``foxglove.layouts``, so
their keys are the app's); they are arranged in the file format of Foxglove's "Import from
file..." (``configById`` + a ``layout`` tree of panel ids). Panels:

- a top-down (orthographic) 3D panel on ``/scene`` and ``/tf``;
- a 3D panel of the morphogen grid ``/morphogen`` with the scene over it;
- a plot of the ``/metrics`` fields over time, and one of the largest gap;
- the raw ``/swarm/state`` message of the current time.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import foxglove.layouts as fl

OUT = Path(__file__).resolve().parents[1] / "docs" / "foxglove" / "ehgrn-layout.json"
METRIC_SERIES = {
    "entrapment_ratio": ("entrapment ratio", "#4e98e2"),
    "tracking_error": ("tracking error (m)", "#f5774d"),
    "min_obstacle_clearance": ("min obstacle clearance (m)", "#7fbf7f"),
    "pattern_count": ("patterns", "#f7df71"),
}


def _config(model) -> dict:
    """A layout type as the app's JSON (None fields left out, as the SDK writes them)."""
    return json.loads(model.to_json())


def _top_down(distance: float) -> fl.ThreeDeeCameraState:
    return fl.ThreeDeeCameraState(
        perspective=False, distance=distance, phi=0.0, theta_offset=0.0, target=(0.0, 0.0, 0.0)
    )


def _three_dee(topics: dict, distance: float) -> dict:
    return _config(
        fl.ThreeDeeConfig(
            camera_state=_top_down(distance),
            follow_mode="follow-none",
            fixed_frame="world",
            topics=topics,
            scene=fl.BaseRendererSceneSettings(
                transforms=fl.BaseRendererTransforms(show_label=False, axis_size=0.2)
            ),
        )
    )


def _plot(series: dict[str, tuple[str, str]]) -> dict:
    return _config(
        fl.PlotConfig(
            paths=[
                fl.PlotSeries(
                    value=f"/metrics.{field}",
                    label=label,
                    color=colour,
                    enabled=True,
                    timestamp_method="receiveTime",
                )
                for field, (label, colour) in series.items()
            ],
            show_legend=True,
            legend_display="top",
            x_axis_val="timestamp",
        )
    )


def build_layout() -> dict:
    scene = fl.BaseRendererSceneUpdateTopicSettings(visible=True)
    morphogen = fl.BaseRendererGridTopicSettings(
        visible=True, color_mode="colormap", color_map="turbo", color_field="morphogen"
    )
    config_by_id = {
        "3D!swarm": _three_dee(
            {"/scene": scene, "/tf": fl.BaseRendererBaseSettings(visible=True)}, 30.0
        ),
        "3D!morphogen": _three_dee({"/morphogen": morphogen, "/scene": scene}, 30.0),
        "Plot!metrics": _plot(METRIC_SERIES),
        "Plot!gap": _plot({"max_gap_deg": ("largest gap (deg)", "#b07fd0")}),
        "RawMessages!state": _config(fl.RawMessagesConfig(topic_path="/swarm/state")),
    }
    layout = {
        "direction": "row",
        "splitPercentage": 55,
        "first": {
            "direction": "column",
            "splitPercentage": 62,
            "first": "3D!swarm",
            "second": "3D!morphogen",
        },
        "second": {
            "direction": "column",
            "splitPercentage": 62,
            "first": {"direction": "column", "first": "Plot!metrics", "second": "Plot!gap"},
            "second": "RawMessages!state",
        },
    }
    return {
        "configById": config_by_id,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": layout,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    out = parser.parse_args().out
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(build_layout(), indent=2) + "\n")
    print(out)


if __name__ == "__main__":
    main()
