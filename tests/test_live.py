"""The live view: ``ehgrn run --live`` as an independent Foxglove WebSocket client sees it.

The client is a plain ``websockets`` connection that follows the protocol's published spec
(github.com/foxglove/ws-protocol, docs/spec.md): JSON ``serverInfo``/``advertise`` text
frames, a ``subscribe`` request, and binary message-data frames (op 0x01, uint32
subscription id, uint64 timestamp, payload; little-endian). The SDK's server names the
protocol ``foxglove.sdk.v1`` (the same messages as ``foxglove.websocket.v1``); the client
offers both, as the Foxglove app does.
"""

import asyncio
import json
import signal
import socket
import struct
import subprocess
import sys
import time

import jsonschema
import pytest
import websockets
from mcap.reader import make_reader

from ehgrn.cli import main
from ehgrn.observers.pace import Pacer
from tests.conftest import start_cli
from tests.test_log import SHORT_SCENE, node_readers  # noqa: F401 - node_readers is a fixture

pytest.importorskip("foxglove", reason="the live view needs the 'live' extra")

SUBPROTOCOLS = ["foxglove.websocket.v1", "foxglove.sdk.v1"]
LIVE_SCENE = SHORT_SCENE.replace("duration = 4.0", "duration = 5.0")
MESSAGE_DATA = 0x01


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def start_run(tmp_path, scene_text: str, *extra: str) -> tuple[subprocess.Popen, int]:
    scene = tmp_path / "scene.toml"
    scene.write_text(scene_text)
    port = free_port()
    process = start_cli("run", scene, "--live", f"127.0.0.1:{port}", *extra)
    return process, port


async def connect(port: int, deadline: float):
    while True:
        try:
            return await websockets.connect(
                f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS, max_size=None
            )
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)


async def watch(port: int, topics: list[str]) -> dict:
    """Connect, read the advertisement, subscribe to ``topics`` and record every message
    (topic, timestamp in ns, JSON payload, receive time on this process's monotonic clock)
    until the server closes the connection at the end of the run."""
    socket_ = await connect(port, time.monotonic() + 60)
    seen = {"subprotocol": socket_.subprotocol, "channels": {}, "messages": []}
    subscriptions = {}
    try:
        async for frame in socket_:
            received = time.monotonic()
            if isinstance(frame, str):
                message = json.loads(frame)
                if message["op"] == "serverInfo":
                    seen["server"] = message
                elif message["op"] == "advertise":
                    for channel in message["channels"]:
                        seen["channels"][channel["topic"]] = channel
                    wanted = [seen["channels"][t]["id"] for t in topics if t in seen["channels"]]
                    if wanted and not subscriptions:
                        subscriptions = dict(enumerate(wanted))
                        request = [{"id": i, "channelId": c} for i, c in subscriptions.items()]
                        await socket_.send(
                            json.dumps({"op": "subscribe", "subscriptions": request})
                        )
            elif frame[0] == MESSAGE_DATA:
                subscription, stamp = struct.unpack_from("<IQ", frame, 1)
                channel = subscriptions[subscription]
                topic = next(t for t, c in seen["channels"].items() if c["id"] == channel)
                seen["messages"].append((topic, stamp, json.loads(frame[13:]), received))
    except websockets.ConnectionClosed:
        pass
    return seen


@pytest.fixture(scope="module")
def live_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("live")
    log = folder / "run.mcap"
    process, port = start_run(folder, LIVE_SCENE, "--log", str(log))
    try:
        seen = asyncio.run(watch(port, ["/tf", "/scene"]))
    finally:
        _, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr.decode()
    return seen, log


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_the_live_view_advertises_the_logs_channels_and_schemas(live_run):
    seen, log = live_run
    assert seen["subprotocol"] in SUBPROTOCOLS
    assert "time" in seen["server"]["capabilities"]
    with open(log, "rb") as stream:
        summary = make_reader(stream).get_summary()
    logged = {
        channel.topic: (summary.schemas[channel.schema_id], channel.message_encoding)
        for channel in summary.channels.values()
    }
    assert set(seen["channels"]) == set(logged)
    assert {"/tf", "/scene", "/morphogen", "/swarm/state", "/metrics"} <= set(logged)
    for topic, advertised in seen["channels"].items():
        schema, encoding = logged[topic]
        assert advertised["encoding"] == encoding == "json"
        assert advertised["schemaName"] == schema.name
        assert advertised["schemaEncoding"] == schema.encoding == "jsonschema"
        assert json.loads(advertised["schema"]) == json.loads(schema.data)


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_subscribed_messages_arrive_and_match_foxglove_schemas(live_run, node_readers):  # noqa: F811
    seen, _ = live_run
    printed = subprocess.run(
        ["node", "schemas.mjs"], cwd=node_readers, check=True, capture_output=True, text=True
    ).stdout
    schemas = json.loads(printed)
    by_topic = {}
    for topic, stamp, payload, _ in seen["messages"]:
        by_topic.setdefault(topic, []).append(stamp)
        schema_name = seen["channels"][topic]["schemaName"]
        jsonschema.validate(payload, schemas[schema_name])
    assert set(by_topic) == {"/tf", "/scene"}, "only what was subscribed, and both of it"
    for stamps in by_topic.values():
        assert len(stamps) >= 10
        assert stamps == sorted(stamps)
        assert all(stamp % 100_000_000 == 0 for stamp in stamps), "sim time at the 10 Hz log rate"
    tf = [payload for topic, _, payload, _ in seen["messages"] if topic == "/tf"]
    assert len(tf[-1]["transforms"]) == 6


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_sim_time_never_runs_ahead_of_the_pace(live_run):
    """Default pace 1 with --live: every message's sim time, counted from the first message
    received, stays within one log period of the wall time since then."""
    seen, _ = live_run
    messages = seen["messages"]
    first_stamp, first_received = messages[0][1], messages[0][3]
    ahead = [
        (stamp - first_stamp) / 1e9 - (received - first_received)
        for _, stamp, _, received in messages
    ]
    assert max(ahead) < 0.1
    assert (messages[-1][1] - first_stamp) / 1e9 > 2.0, "the window covers seconds of sim time"


def test_a_port_in_use_is_refused_with_one_line_before_anything_runs(tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text(LIVE_SCENE)
    log = tmp_path / "run.mcap"
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        status = main(["run", str(scene), "--log", str(log), "--live", f"127.0.0.1:{port}"])
    stderr = capsys.readouterr().err
    assert status == 2
    assert len(stderr.strip().splitlines()) == 1
    assert "--live" in stderr and str(port) in stderr
    assert not log.exists()


@pytest.mark.parametrize(
    ("flags", "field"),
    [
        (["--live", "localhost"], "--live"),
        (["--live", "h:99999"], "--live"),
        (["--pace", "0"], "--pace"),
        (["--pace", "nan"], "--pace"),
    ],
)
def test_bad_live_and_pace_values_are_refused(tmp_path, capsys, flags, field):
    scene = tmp_path / "scene.toml"
    scene.write_text(LIVE_SCENE)
    log = tmp_path / "run.mcap"
    assert main(["run", str(scene), "--log", str(log), *flags]) == 2
    stderr = capsys.readouterr().err
    assert len(stderr.strip().splitlines()) == 1 and field in stderr
    assert not log.exists()


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_ctrl_c_stops_the_live_view_and_finishes_the_log(tmp_path):
    log = tmp_path / "run.mcap"
    process, port = start_run(
        tmp_path, LIVE_SCENE.replace("duration = 5.0", "duration = 600.0"), "--log", str(log)
    )

    async def wait_for_the_first_message():
        socket_ = await connect(port, time.monotonic() + 60)
        async for frame in socket_:
            if isinstance(frame, str) and json.loads(frame)["op"] == "advertise":
                channel = json.loads(frame)["channels"][0]["id"]
                request = [{"id": 0, "channelId": channel}]
                await socket_.send(json.dumps({"op": "subscribe", "subscriptions": request}))
            elif isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                break
        await socket_.close()

    asyncio.run(wait_for_the_first_message())
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr.decode()
    with open(log, "rb") as stream:
        assert make_reader(stream).get_summary() is not None
    with socket.socket() as again:  # the server let its port go
        again.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        again.bind(("127.0.0.1", port))


def test_the_pacer_holds_each_sample_until_its_wall_time():
    now = [100.0]
    slept = []

    def sleep(seconds):
        slept.append(seconds)
        now[0] += seconds

    pacer = Pacer(2.0, clock=lambda: now[0], sleep=sleep)
    pacer.start(None)
    for sim_time, compute in [(0.0, 0.0), (1.0, 0.1), (2.0, 0.1), (3.0, 2.0), (4.0, 0.0)]:
        now[0] += compute
        pacer.sample(type("S", (), {"time": sim_time})())
        assert now[0] >= 100.0 + sim_time / 2.0 - 1e-9
    assert slept == pytest.approx([0.4, 0.4, 0.5])  # behind at 3 s: no sleep, none owed later


def test_without_the_sdk_live_is_refused_with_the_extra_to_install(monkeypatch):
    from ehgrn.errors import InputError
    from ehgrn.observers import live

    monkeypatch.setitem(sys.modules, "foxglove", None)
    with pytest.raises(InputError, match=r"ehgrn\[live\]"):
        live.LiveServer("127.0.0.1", free_port(), [])
