#!/usr/bin/env python3
"""A ROS 2 robot on rmw_zenoh, without ROS: its router, and its nodes playing a recording.

    python3 scripts/rmw_zenoh_robot.py router --listen tcp/127.0.0.1:7447
    python3 scripts/rmw_zenoh_robot.py play sample_data/nominal.mcap --router tcp/127.0.0.1:7447

`router` opens a Zenoh router with rmw_zenoh's router settings that matter here (router mode,
multicast scouting off, gossip on, `peers_failover_brokering: false`: the router does not
forward between peers, which rmw_zenoh's releases have set either way) and runs until SIGINT or
SIGTERM.

`play` makes one node per topic of the recording, each in a Zenoh session of its own as an
rmw_zenoh process has (a peer that listens on `tcp/127.0.0.1:0`, connects to the router,
multicast off), with its graph tokens (`@ros2_lv/...` NN and MP, mangled names, the RIHS01 hash
and the compact QoS) and its publisher on `<domain>/<topic>/<dds type>/<hash>`; each sample
carries rmw_zenoh's 33-byte attachment (sequence from 1 per publisher, source timestamp, the
publisher's GID: the XXH3-128 of its token, low half first), made with zenoh.ext's serializer
as rmw_zenoh makes it with zenoh-cpp's. It waits for a subscriber on every topic (at most
`--wait` s, then plays if any has one), then plays the recording's
messages at `--speed` times their pace (`--from`/`--until`: a slice, seconds after the first
message), and prints one JSON line when done.

The type hashes are the ROS packages' published values (a table here), not computed: the point
is a publisher that is not the monitor's code.
"""

import argparse
import json
import signal
import sys
import threading
import time

import xxhash
import zenoh
from mcap.reader import make_reader
from zenoh.ext import Int64, z_serialize

# RIHS01 hashes as the Jazzy message packages publish them.
TYPE_HASHES = {
    "nav_msgs/msg/Odometry": "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
    "sensor_msgs/msg/Imu": "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b",
    "sensor_msgs/msg/LaserScan": "RIHS01_64c191398013af96509d518dac71d5164f9382553fce5c1f8cca5be7924bd828",
    "geometry_msgs/msg/PoseStamped": "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
    "geometry_msgs/msg/PoseWithCovarianceStamped": (
        "RIHS01_26432f9803e43727d3c8f668d1fdb3c630f548af631e2f4e31382371bfea3b6e"
    ),
}

# The QoS a driver offers: sensor data (best effort, depth 5) for the laser and the IMU,
# rclcpp's reliable depth 10 otherwise; compact as rmw_zenoh writes it.
SENSOR_QOS = "2::,5:,:,:,,"
DEFAULT_QOS = "::,10:,:,:,,"


def dds_type(ros_type: str) -> str:
    package, kind, name = ros_type.split("/")
    return f"{package}::{kind}::dds_::{name}_"


def mangle(name: str) -> str:
    return name.replace("/", "%")


def gid(token: str) -> bytes:
    h = xxhash.xxh3_128(token.encode()).intdigest()
    return (h & (2**64 - 1)).to_bytes(8, "little") + (h >> 64).to_bytes(8, "little")


def stop_on_signals() -> threading.Event:
    stop = threading.Event()
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.set())
    return stop


def router(args) -> int:
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("router"))
    config.insert_json5("listen/endpoints", json.dumps([args.listen]))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("scouting/gossip/enabled", "true")
    config.insert_json5("routing/router/peers_failover_brokering", "false")
    stop = stop_on_signals()
    with zenoh.open(config) as session:
        print(json.dumps({"event": "router", "zid": str(session.zid()), "listen": args.listen}), flush=True)
        stop.wait()
    return 0


class Node:
    """One rmw_zenoh process with one node publishing one topic."""

    def __init__(self, router_endpoint: str, domain: int, topic: str, ros_type: str):
        config = zenoh.Config()
        config.insert_json5("mode", json.dumps("peer"))
        config.insert_json5("listen/endpoints", json.dumps(["tcp/127.0.0.1:0"]))
        config.insert_json5("connect/endpoints", json.dumps([router_endpoint]))
        config.insert_json5("scouting/multicast/enabled", "false")
        self.session = zenoh.open(config)
        zid = str(self.session.zid())
        name = "".join(c if c.isalnum() else "_" for c in topic.strip("/")) + "_node"
        type_hash = TYPE_HASHES.get(ros_type, "TypeHashNotSupported")
        qos = SENSOR_QOS if ros_type in ("sensor_msgs/msg/LaserScan", "sensor_msgs/msg/Imu") else DEFAULT_QOS
        head = f"@ros2_lv/{domain}/{zid}/0/{{eid}}/{{kind}}/%/%/{name}"
        self.node_token = head.format(eid=0, kind="NN")
        self.pub_token = (
            head.format(eid=1, kind="MP") + f"/{mangle(topic)}/{dds_type(ros_type)}/{type_hash}/{qos}"
        )
        self.tokens = [self.session.liveliness().declare_token(t) for t in (self.node_token, self.pub_token)]
        key = f"{domain}/{topic.strip('/')}/{dds_type(ros_type)}/{type_hash}"
        # Blocking rather than rmw_zenoh's dropping under congestion: a recording played faster
        # than real time on a loaded machine must arrive whole for the test to compare it.
        self.publisher = self.session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)
        self.gid = gid(self.pub_token)
        self.sequence = 0

    def put(self, data: bytes) -> None:
        self.sequence += 1
        attachment = z_serialize((Int64(self.sequence), Int64(time.time_ns()), self.gid))
        self.publisher.put(data, attachment=attachment)

    def close(self) -> None:
        for t in self.tokens:
            t.undeclare()
        self.session.close()


def play(args) -> int:
    if args.speed <= 0:
        print("--speed must be positive", file=sys.stderr)
        return 2
    stop = stop_on_signals()
    with open(args.recording, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None:
            print(f"{args.recording}: no summary", file=sys.stderr)
            return 1
        nodes = {}
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            if channel.message_encoding == "cdr" and schema is not None and schema.name.count("/") == 2:
                nodes[channel.id] = Node(args.router, args.domain, channel.topic, schema.name)
        try:
            # Zenoh keeps nothing for a subscriber that comes later: wait until every topic has
            # one (a monitor's subscriptions reach each node's session in their own time, after
            # a router restart too), or, past --wait, until any has.
            until = time.monotonic() + args.wait
            while not all(n.publisher.matching_status.matching for n in nodes.values()):
                if time.monotonic() > until or stop.is_set():
                    if not any(n.publisher.matching_status.matching for n in nodes.values()):
                        print(f"no subscriber within {args.wait} s", file=sys.stderr)
                        return 1
                    print("some topics have no subscriber; playing anyway", file=sys.stderr)
                    break
                time.sleep(0.05)
            time.sleep(0.2)
            first = None
            start = time.monotonic()
            count = 0
            for _, channel, message in reader.iter_messages(log_time_order=True):
                node = nodes.get(channel.id)
                if node is None or stop.is_set():
                    continue
                first = message.log_time if first is None else first
                offset_s = (message.log_time - first) * 1e-9
                if offset_s < args.start or (args.until is not None and offset_s >= args.until):
                    continue
                delay = (offset_s - args.start) / args.speed - (time.monotonic() - start)
                if delay > 0:
                    time.sleep(delay)
                node.put(message.data)
                count += 1
            # Let the last messages leave before the sessions close.
            time.sleep(args.linger)
            print(json.dumps({"event": "played", "messages": count, "nodes": len(nodes)}), flush=True)
        finally:
            for node in nodes.values():
                node.close()
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("router", help="run a router with rmw_zenoh's settings until SIGINT/SIGTERM")
    r.add_argument("--listen", default="tcp/127.0.0.1:7447")
    p = sub.add_parser("play", help="play a recording as the robot's nodes")
    p.add_argument("recording", help="a ROS 2 .mcap file")
    p.add_argument("--router", default="tcp/127.0.0.1:7447", help="the router's endpoint")
    p.add_argument("--domain", type=int, default=0)
    p.add_argument("--speed", type=float, default=1.0, help="multiple of real time")
    p.add_argument("--from", dest="start", type=float, default=0.0, help="seconds after the first message")
    p.add_argument("--until", type=float, default=None, help="seconds after the first message")
    p.add_argument("--wait", type=float, default=30.0, help="seconds to wait at most for a subscriber")
    p.add_argument("--linger", type=float, default=1.0, help="seconds to stay after the last message")
    args = parser.parse_args()
    return router(args) if args.command == "router" else play(args)


if __name__ == "__main__":
    sys.exit(main())
