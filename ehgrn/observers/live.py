"""Live view: the run served over the Foxglove WebSocket protocol while it simulates.

The Foxglove SDK (``foxglove-sdk``, the ``live`` extra) runs the server; every channel of
``channels.run_channels`` goes out through the SDK's generic ``Channel`` with JSON encoding
and the same JSON schema as in the MCAP log, so one Foxglove layout serves both. Message
times are sim time in integer nanoseconds, and the server broadcasts sim time as its clock.
"""

from __future__ import annotations

import socket
from collections.abc import Sequence

from ehgrn.errors import InputError
from ehgrn.observers.channels import ChannelSpec, message_bytes, nanoseconds
from ehgrn.samples import Sample

DEFAULT_ADDRESS = "127.0.0.1:8765"


def parse_address(text: str, source: str = "command line", field: str = "--live") -> tuple:
    """``HOST:PORT`` (port 1-65535) as ``(host, port)``."""
    host, colon, port = text.rpartition(":")
    if not colon or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise InputError(source, field, f"must be HOST:PORT with a port in 1-65535, got {text!r}")
    return host.strip("[]"), int(port)


def check_port_free(host: str, port: int, field: str = "--live") -> None:
    """Bind ``host:port`` once and let it go: a port in use is refused before anything runs.

    SO_REUSEADDR as the SDK's server binds: connections of an earlier run that linger in
    TIME_WAIT do not count, another listening server does."""
    try:
        family = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0][0]
        with socket.socket(family, socket.SOCK_STREAM) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            probe.bind((host, port))
            probe.listen()
    except OSError as error:
        reason = error.strerror or str(error)
        raise InputError(
            "command line", field, f"cannot serve on {host}:{port} ({reason})"
        ) from None


def _foxglove():
    try:
        import foxglove
        import foxglove.websocket
    except ImportError:
        raise InputError(
            "command line", "--live", "needs the Foxglove SDK: pip install 'ehgrn[live]'"
        ) from None
    return foxglove


class LiveServer:
    """Observer that publishes every sample to the Foxglove clients connected to it.

    The server starts in the constructor (so a failure to serve happens before the run) and
    stops in ``finish``. A channel no client subscribes to costs nothing: its messages are
    not even encoded.
    """

    def __init__(self, host: str, port: int, channels: Sequence[ChannelSpec]) -> None:
        foxglove = _foxglove()
        self._context = foxglove.Context()
        try:
            self.server = foxglove.start_server(
                name="ehgrn",
                host=host,
                port=port,
                capabilities=[foxglove.websocket.Capability.Time],
                context=self._context,
            )
        except Exception as error:  # noqa: BLE001 - the SDK raises its own error types
            raise InputError(
                "command line", "--live", f"cannot serve on {host}:{port} ({error})"
            ) from None
        self.address = f"{host}:{self.server.port}"
        self._stopped = False
        self._channels = []
        try:
            for spec in channels:
                schema = foxglove.Schema(
                    name=spec.schema_name, encoding="jsonschema", data=spec.schema_text
                )
                channel = foxglove.Channel(
                    spec.topic, schema=schema, message_encoding="json", context=self._context
                )
                self._channels.append((spec, channel))
        except BaseException:  # Ctrl-C here too: no server left running
            self.finish()
            raise

    # Observer ----------------------------------------------------------------------------
    def start(self, simulation) -> None:
        """The server is already up."""

    def sample(self, sample: Sample) -> None:
        stamp = nanoseconds(sample.time)
        for spec, channel in self._channels:
            if not channel.has_sinks():
                continue
            message = spec.encode(sample)
            if message is not None:
                channel.log(message_bytes(message), log_time=stamp)
        self.server.broadcast_time(stamp)

    def finish(self, simulation=None) -> None:
        if self._stopped:
            return
        self._stopped = True
        for _, channel in self._channels:
            channel.close()
        self.server.stop()
