"""Reads a rosbag2 bag directory with rosbags, an independent reader (Ternaris), and
deserializes every message with rosbags' own message types of one ROS 2 distribution.

usage: read_bag.py BAG_DIR humble|jazzy
Prints one JSON object: the bag's version, ros_distro, message count, per-topic counts,
the topics whose type hash differs from rosbags' own, and messages that failed to decode.
"""
import json
import re
import sys
from pathlib import Path

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

bag, distro = Path(sys.argv[1]), sys.argv[2]
store = get_typestore({"humble": Stores.ROS2_HUMBLE, "jazzy": Stores.ROS2_JAZZY}[distro])
failed, counts, hash_mismatch = [], {}, []
with Reader(bag) as reader:
    for c in reader.connections:
        # A type hash the bag states must be the one rosbags computes for the type.
        if c.digest and c.digest.startswith("RIHS01_"):
            if c.digest != store.hash_rihs01(c.msgtype):
                hash_mismatch.append(c.topic)
    for connection, _t, raw in reader.messages():
        counts[connection.topic] = counts.get(connection.topic, 0) + 1
        try:
            msg = store.deserialize_cdr(raw, connection.msgtype)
            # Re-encoding gives the same bytes: nothing was left unread or misread.
            if bytes(store.serialize_cdr(msg, connection.msgtype)) != bytes(raw):
                failed.append([connection.topic, "re-encodes differently"])
        except Exception as e:  # noqa: BLE001 - every failure is reported
            failed.append([connection.topic, repr(e)])
    version = int(re.search(r"^  version: (\d+)$", (bag / "metadata.yaml").read_text(),
                            re.MULTILINE).group(1))
    print(json.dumps({
        "version": version,
        "ros_distro": reader.ros_distro,
        "message_count": reader.message_count,
        "counts": counts,
        "hashes": sum(1 for c in reader.connections if c.digest.startswith("RIHS01_")),
        "hash_mismatch": hash_mismatch,
        "failed": failed[:10],
        "failures": len(failed),
    }))
