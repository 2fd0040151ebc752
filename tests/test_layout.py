"""The shipped Foxglove layout (docs/foxglove/ehgrn-layout.json) reads a fresh log."""

import importlib.util
import json

import pytest
from mcap.reader import make_reader

from tests.conftest import ROOT

LAYOUT = ROOT / "docs" / "foxglove" / "ehgrn-layout.json"
PANEL_TYPES = {"3D", "Plot", "RawMessages", "Table"}


def _panel_ids(tree) -> list[str]:
    if isinstance(tree, str):
        return [tree]
    return _panel_ids(tree["first"]) + _panel_ids(tree["second"])


def _named_paths(config: dict) -> list[str]:
    """Every topic or message path a panel configuration names."""
    paths = list(config.get("topics", {}))
    paths += [series["value"] for series in config.get("paths", [])]
    if "topicPath" in config:
        paths.append(config["topicPath"])
    return paths


def _split(path: str, topics: set[str]) -> tuple[str, str]:
    """A message path as (topic, field path): the longest logged topic it starts with."""
    for topic in sorted(topics, key=len, reverse=True):
        if path == topic or path.startswith(topic + "."):
            return topic, path[len(topic) + 1 :]
    raise AssertionError(f"{path} names no topic of the log ({sorted(topics)})")


def test_every_topic_and_field_the_layout_names_is_in_a_fresh_log(logged_run):
    folder, _ = logged_run
    layout = json.loads(LAYOUT.read_text())
    with open(folder / "run.mcap", "rb") as stream:
        reader = make_reader(stream)
        topics = {channel.topic for channel in reader.get_summary().channels.values()}
        last = {}
        for _, channel, message in reader.iter_messages():
            last[channel.topic] = json.loads(message.data)
    named = [path for config in layout["configById"].values() for path in _named_paths(config)]
    assert {"/scene", "/tf", "/morphogen", "/swarm/state"} <= {_split(p, topics)[0] for p in named}
    for path in named:
        topic, field = _split(path, topics)
        if field:
            assert field in last[topic], f"{path}: no field {field!r} in {topic} messages"
    plotted = [p for p in named if p.startswith("/metrics.")]
    assert {"/metrics.entrapment_ratio", "/metrics.tracking_error"} <= set(plotted)


def test_the_layout_is_in_foxglove_import_format_with_every_panel_placed():
    layout = json.loads(LAYOUT.read_text())
    assert {"configById", "layout", "globalVariables", "userNodes"} <= set(layout)
    placed = _panel_ids(layout["layout"])
    assert sorted(placed) == sorted(layout["configById"])
    assert {panel.split("!")[0] for panel in placed} <= PANEL_TYPES
    swarm = layout["configById"]["3D!swarm"]
    assert swarm["cameraState"]["perspective"] is False, "top-down"
    assert {"/scene", "/tf"} <= set(swarm["topics"])


def test_the_shipped_layout_is_what_the_tool_writes():
    pytest.importorskip("foxglove")
    spec = importlib.util.spec_from_file_location(
        "layout_tool", ROOT / "tools" / "foxglove_layout.py"
    )
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    assert json.loads(LAYOUT.read_text()) == tool.build_layout()
