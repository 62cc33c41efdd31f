#!/usr/bin/env python3
"""What `ros2 topic echo TOPIC` does on rmw_zenoh, without ROS: find TOPIC's type from the
graph's liveliness tokens alone, subscribe, and count the messages and the lost ones.

    python3 scripts/ros2_graph_echo.py /diagnostics /robot_vitals/health --router tcp/127.0.0.1:7447

It joins the graph as rmw_zenoh does (a peer of the router, multicast off): a liveliness query
and subscriber on `@ros2_lv/<domain>/**`, every token parsed as rmw_zenoh's `Entity::make` parses
one (at least 9 parts, none empty, the admin space, the entity kind, for an endpoint 13 parts and
a QoS string of 6 fields with 2, 2, 3 sub-fields). For each topic asked, once a publisher's token
names it, it subscribes to `<domain>/<topic>/<dds type>/<hash>` from that token, and for each
sample reads rmw_zenoh's attachment (int64 sequence, int64 timestamp, 16-byte GID, with
zenoh.ext's deserializer), checks that the GID is the XXH3-128 of a publisher token of that topic
(low half first), and that each GID's sequence goes 1, 2, 3: a gap is a lost message, as
rmw_zenoh reports one (`ros2 topic echo` prints "A message was lost!!!").

It prints JSON lines: `graph` whenever the graph changes once the publishers of every topic
asked are known (their node, type, hash and QoS; the subscriptions' topics and types), `gone` when a node named by --watch-node loses all its tokens, and at the
end (after --duration s, or SIGINT/SIGTERM) `summary`: per topic the messages, the lost ones, the
GIDs seen and whether each matched a token; and the tokens still there.
"""

import argparse
import json
import signal
import sys
import threading
import time

import xxhash
import zenoh
from zenoh.ext import Int64, z_deserialize

ADMIN_SPACE = "@ros2_lv"
KINDS = {"NN", "MP", "MS", "SS", "SC"}


def demangle(name: str) -> str:
    return name.replace("%", "/")


def parse_qos(text: str):
    """rmw_zenoh's keyexpr_to_qos: 6 `:` fields; history 2, deadline 2, lifespan 2 and
    liveliness 3 `,` sub-fields; empty means rmw_zenoh's default."""
    parts = text.split(":")
    if len(parts) < 6:
        return None
    history, deadline, lifespan, liveliness = (parts[i].split(",") for i in (2, 3, 4, 5))
    if len(history) < 2 or len(deadline) < 2 or len(lifespan) < 2 or len(liveliness) < 3:
        return None
    numbers = [parts[0], parts[1], history[0], history[1], *deadline, *lifespan, *liveliness]
    if any(n and not n.isdigit() for n in numbers):
        return None
    return {
        "reliability": {"": "reliable", "1": "reliable", "2": "best_effort"}.get(parts[0], parts[0]),
        "durability": {"": "volatile", "1": "transient_local", "2": "volatile"}.get(parts[1], parts[1]),
        "depth": int(history[1]) if history[1] else 42,
    }


def parse_token(key: str):
    """rmw_zenoh's Entity::make(keyexpr): None where it would refuse the token."""
    parts = key.split("/")
    if len(parts) < 9 or any(p == "" for p in parts) or parts[0] != ADMIN_SPACE or parts[5] not in KINDS:
        return None
    entity = {
        "domain": int(parts[1]),
        "zid": parts[2],
        "nid": parts[3],
        "id": parts[4],
        "kind": parts[5],
        "enclave": demangle(parts[6]),
        "namespace": demangle(parts[7]),
        "node": demangle(parts[8]),
        "token": key,
    }
    if entity["kind"] != "NN":
        if len(parts) < 13:
            return None
        qos = parse_qos(parts[12])
        if qos is None:
            return None
        entity.update(topic=demangle(parts[9]), type=demangle(parts[10]), hash=demangle(parts[11]), qos=qos)
    return entity


def ros_type(dds: str) -> str:
    namespace, _, name = dds.rpartition("::dds_::")
    return namespace.replace("::", "/") + "/" + name.rstrip("_")


def gid_of(token: str) -> bytes:
    h = xxhash.xxh3_128(token.encode()).intdigest()
    return (h & (2**64 - 1)).to_bytes(8, "little") + (h >> 64).to_bytes(8, "little")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("topics", nargs="+")
    parser.add_argument("--router", default="tcp/127.0.0.1:7447")
    parser.add_argument("--mode", choices=["peer", "client"], default="peer")
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--watch-node", default=None, help="report when this node's tokens are all gone")
    args = parser.parse_args()

    stop = threading.Event()
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.set())
    lock = threading.Lock()
    tokens = {}  # key -> parsed entity
    invalid = []
    stats = {t: {"messages": 0, "lost": 0, "gids": {}, "bad_attachments": 0, "keys": []} for t in args.topics}
    last_seq = {}  # (topic, gid) -> last sequence
    subscribers = []
    subscribed = set()
    announced = [None]  # the last graph printed
    seen_watched = [False]

    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(args.mode))
    if args.mode == "peer":
        config.insert_json5("listen/endpoints", json.dumps(["tcp/127.0.0.1:0"]))
    config.insert_json5("connect/endpoints", json.dumps([args.router]))
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)

    def on_sample(topic):
        def handler(sample):
            with lock:
                s = stats[topic]
                s["messages"] += 1
                raw = sample.attachment
                try:
                    seq, _stamp, gid = z_deserialize(tuple[Int64, Int64, bytes], raw)
                    ok = raw is not None and len(raw.to_bytes()) == 33 and len(gid) == 16
                except Exception:
                    ok = False
                if not ok:
                    s["bad_attachments"] += 1
                    return
                publishers = [e for e in tokens.values() if e["kind"] == "MP" and e.get("topic") == topic]
                matched = any(gid_of(e["token"]) == gid for e in publishers)
                g = s["gids"].setdefault(gid.hex(), {"first": seq, "last": seq, "matches_token": matched})
                g["matches_token"] = g["matches_token"] or matched
                previous = last_seq.get((topic, gid))
                if previous is not None and seq > previous + 1:
                    s["lost"] += seq - previous - 1
                last_seq[(topic, gid)] = seq
                g["last"] = seq

        return handler

    def update_graph():
        # Called with the lock held: subscribe to each topic once a publisher names it.
        for topic in args.topics:
            publishers = [e for e in tokens.values() if e["kind"] == "MP" and e.get("topic") == topic]
            for e in publishers:
                key = f"{args.domain}/{topic.strip('/')}/{e['type'].replace('/', '%')}/{e['hash']}"
                if key not in subscribed:
                    subscribed.add(key)
                    stats[topic]["keys"].append(key)
                    subscribers.append(session.declare_subscriber(key, on_sample(topic)))
        if all(stats[t]["keys"] for t in args.topics):
            graph = {
                t: [
                    {"node": e["node"], "type": ros_type(e["type"]), "hash": e["hash"], "qos": e["qos"]}
                    for e in tokens.values()
                    if e["kind"] == "MP" and e.get("topic") == t
                ]
                for t in args.topics
            }
            subs = sorted({(e["topic"], ros_type(e["type"])) for e in tokens.values() if e["kind"] == "MS"})
            line = json.dumps({"event": "graph", "publishers": graph, "subscriptions": subs})
            if line != announced[0]:
                announced[0] = line
                print(line, flush=True)
        if args.watch_node:
            present = any(e["node"] == args.watch_node for e in tokens.values())
            if present:
                seen_watched[0] = True
            elif seen_watched[0]:
                seen_watched[0] = False
                print(json.dumps({"event": "gone", "node": args.watch_node}), flush=True)

    def on_token(sample):
        key = str(sample.key_expr)
        with lock:
            if sample.kind == zenoh.SampleKind.PUT:
                entity = parse_token(key)
                if entity is None:
                    invalid.append(key)
                    return
                tokens[key] = entity
            else:
                tokens.pop(key, None)
            update_graph()

    liveliness = session.liveliness().declare_subscriber(f"{ADMIN_SPACE}/{args.domain}/**", on_token, history=True)
    until = time.monotonic() + args.duration
    while not stop.is_set() and time.monotonic() < until:
        time.sleep(0.05)
    with lock:
        summary = {
            "event": "summary",
            "topics": stats,
            "invalid_tokens": invalid,
            "tokens": sorted(tokens),
        }
    print(json.dumps(summary), flush=True)
    liveliness.undeclare()
    for s in subscribers:
        s.undeclare()
    session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
