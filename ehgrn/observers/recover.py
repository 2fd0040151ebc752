"""``ehgrn recover``: an unfinished or damaged log rewritten as a finished, indexed MCAP file.

Everything readable (schemas, channels, messages, metadata, attachments) is read as a
stream and written again with mcap's own ``Writer``; the end record says ``complete: false``
unless the original run had finished.
"""

from __future__ import annotations

from pathlib import Path

from mcap.writer import CompressionType, Writer

from ehgrn import __version__
from ehgrn.errors import InputError
from ehgrn.observers.log_reader import END_METADATA, read_records
from ehgrn.outputs import atomic_path, check_outputs


def recover(source: str | Path, destination: str | Path) -> dict:
    """Rewrite ``source`` as a finished log at ``destination``; returns what was kept."""
    check_outputs({"IN": source}, {"OUT": destination})
    records = read_records(source)
    if not records.messages and not records.metadata:
        raise InputError(str(source), "log", "holds nothing readable to recover")
    ends = [m for m in records.metadata if m.name == END_METADATA]
    complete = bool(ends) and ends[-1].metadata.get("complete") == "true" and records.finished
    last_time = max((m.log_time for m in records.messages), default=0) / 1e9
    with atomic_path(destination) as temporary, open(temporary, "wb") as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(
            profile=records.header.profile if records.header else "",
            library=f"ehgrn {__version__} (recovered)",
        )
        schema_ids = {
            old: writer.register_schema(schema.name, schema.encoding, schema.data)
            for old, schema in sorted(records.schemas.items())
        }
        channel_ids = {
            old: writer.register_channel(
                channel.topic,
                channel.message_encoding,
                schema_ids.get(channel.schema_id, 0),
                dict(channel.metadata),
            )
            for old, channel in sorted(records.channels.items())
        }
        kept = 0
        for message in sorted(records.messages, key=lambda m: m.log_time):
            if message.channel_id in channel_ids:
                writer.add_message(
                    channel_ids[message.channel_id],
                    message.log_time,
                    message.data,
                    message.publish_time,
                    message.sequence,
                )
                kept += 1
        for record in records.metadata:
            if record.name != END_METADATA:
                writer.add_metadata(record.name, dict(record.metadata))
        for attachment in records.attachments:
            writer.add_attachment(
                attachment.create_time,
                attachment.log_time,
                attachment.name,
                attachment.media_type,
                attachment.data,
            )
        writer.add_metadata(
            END_METADATA,
            {
                "complete": str(complete).lower(),
                "sim_time": f"{last_time:.9g}",
                "recovered": "true",
            },
        )
        writer.finish()
    return {
        "messages": kept,
        "skipped_chunks": records.skipped_chunks,
        "was_finished": records.finished,
        "complete": complete,
        "last_time": last_time,
    }
