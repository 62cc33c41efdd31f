"""Rewrites an MCAP recording with the `mcap` Python package's own writer (mcap 1.6.0): the same
schemas, channels and messages in log-time order, chunked and compressed as that writer does
by default (zstd, 1 MiB chunks, with message indexes and a summary). `benches/read.rs` reads the
result as a recording this tool did not write (issue 25).

    python3 benches/third_party_writer.py IN.mcap OUT.mcap
"""

import sys

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer


def main(src: str, dst: str) -> None:
    with open(src, "rb") as f_in, open(dst + ".partial", "wb") as f_out:
        reader = make_reader(f_in)
        writer = Writer(f_out, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library="mcap-python third_party_writer.py")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        count = 0
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic,
                    channel.message_encoding,
                    schemas.get(channel.schema_id, 0),
                    channel.metadata,
                )
            writer.add_message(
                channels[channel.id],
                message.log_time,
                message.data,
                message.publish_time,
                message.sequence,
            )
            count += 1
        writer.finish()
    import os

    os.replace(dst + ".partial", dst)
    print(f"{dst}: {count} messages, {os.path.getsize(dst) / 1e6:.1f} MB", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
