#!/usr/bin/env python3
"""Play a ROS 2 MCAP recording's messages over Zenoh, as a robot on rmw_zenoh would publish
them: for trying `robot-vitals monitor` and `robot-vitals tune --live` without a robot or a ROS
installation.

    pip install eclipse-zenoh mcap
    robot-vitals tune --live --stamps header           # connects to tcp/localhost:7447
    python3 scripts/zenoh_play.py sample_data/laser_noise.mcap --listen tcp/127.0.0.1:7447

The session listens where it is told (the tool connects to it, as it would to the robot's
router), with multicast scouting off, and plays once a subscriber is there. Keys are rmw_zenoh's
(`<domain>/<topic>/<pkg>::msg::dds_::<Type>_/RIHS01_<hash>`) or, with `--key-format ros2dds`,
the topic name alone; the payloads are the recording's CDR bytes as they are. The type hash is
a placeholder: the tool subscribes with a wildcard for it.

Written here rather than taken from a library because `ros2 bag play` needs ROS, and the point
is to need none; the mcap and eclipse-zenoh packages do the reading and the transport.
"""

import argparse
import json
import sys
import time

import zenoh
from mcap.reader import make_reader


def dds_type(ros_type: str) -> str:
    """`nav_msgs/msg/Odometry` as rmw_zenoh names it: `nav_msgs::msg::dds_::Odometry_`."""
    package, kind, name = ros_type.split("/")
    return f"{package}::{kind}::dds_::{name}_"


def key(topic: str, ros_type: str, key_format: str, domain: int) -> str:
    name = topic.lstrip("/")
    if key_format == "ros2dds":
        return name
    return f"{domain}/{name}/{dds_type(ros_type)}/RIHS01_{'0' * 64}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", help="a ROS 2 .mcap file")
    parser.add_argument("--listen", default="tcp/127.0.0.1:7447", help="endpoint to listen on")
    parser.add_argument("--speed", type=float, default=1.0, help="multiple of real time")
    parser.add_argument("--key-format", choices=["rmw_zenoh", "ros2dds"], default="rmw_zenoh")
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument(
        "--wait", type=float, default=30.0, help="seconds to wait at most for a subscriber before playing"
    )
    args = parser.parse_args()
    if args.speed <= 0:
        parser.error("--speed must be positive")

    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("peer"))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("listen/endpoints", json.dumps([args.listen]))
    with zenoh.open(config) as session, open(args.recording, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None:
            print(f"{args.recording}: no summary (an unfinished file?)", file=sys.stderr)
            return 1
        publishers = {}
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            if channel.message_encoding == "cdr" and schema is not None and schema.name.count("/") == 2:
                k = key(channel.topic, schema.name, args.key_format, args.domain)
                publishers[channel.id] = session.declare_publisher(k)
        # Zenoh keeps nothing for a subscriber that comes later: wait for the tool to subscribe
        # (its subscriptions are declared together, so a moment after the first, all are in).
        until = time.monotonic() + args.wait
        while not any(p.matching_status.matching for p in publishers.values()):
            if time.monotonic() > until:
                print(f"no subscriber within {args.wait} s: is the tool connected?", file=sys.stderr)
                return 1
            time.sleep(0.05)
        time.sleep(0.5)
        first = None
        start = time.monotonic()
        count = 0
        for _, channel, message in reader.iter_messages(log_time_order=True):
            publisher = publishers.get(channel.id)
            if publisher is None:
                continue
            first = message.log_time if first is None else first
            due = (message.log_time - first) * 1e-9 / args.speed
            delay = due - (time.monotonic() - start)
            if delay > 0:
                time.sleep(delay)
            publisher.put(message.data)
            count += 1
        print(f"played {count} message(s) on {len(publishers)} key(s)", file=sys.stderr)
        # Let the last messages leave before the session closes.
        time.sleep(1.0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
