"""Independent Zenoh peers for tograsp's bridge tests (eclipse-zenoh + rosbags, not tograsp code).

  zenoh_peer.py controller EP [--late] [--listen | --client]
      A robot controller: connects to the bridge at EP (with --listen: listens on EP for the
      bridge to connect; peer mode, multicast scouting off; with --client: a client of the router
      at EP),
      subscribes to the PoseStamped rmw_zenoh key 0/tograsp/grasp/geometry_msgs::msg::dds_::PoseStamped_/*
      and to tograsp/grasp/detail, deserialises the pose with rosbags, checks the 33-byte rmw_zenoh
      attachment, and acknowledges each detail on tograsp/grasp/ack (with --late: only from an id's
      second attempt on). Prints one JSON line per event: ready, liveliness (the @ros2_lv tokens it
      sees), pose, detail, ack. Reads stdin; exits when stdin closes.
  zenoh_peer.py robot EP
      A robot beside headless mode: connects to EP, subscribes to the rmw_zenoh keys of the
      PoseArray /tograsp/grasps, the PointCloud2 /tograsp/heatmap and the MarkerArray
      /tograsp/markers, deserialises them with rosbags (the heatmap's fields read with NumPy) and
      checks their attachments. Prints one JSON line per event: liveliness, ready, poses, heatmap,
      markers. Reads stdin; exits when stdin closes.
  zenoh_peer.py router EP
      A zenohd-style router listening on EP (the Python binding in router mode); prints "ready",
      runs until stdin closes.
  zenoh_peer.py camera EP DIR COUNT [--client]
      A camera: publishes the rosbags-serialised PointCloud2 files reference.py pointcloud2 DIR
      wrote (little- then big-endian, alternating) COUNT times on the rmw_zenoh key of
      /camera/depth/points with an rmw_zenoh attachment, 50 ms apart; prints "sent N". With
      --client it connects to EP as a client of a router.
  zenoh_peer.py tf-robot EP DIR
      A robot's transforms as rmw_zenoh (0.2.2 and later) sends them: connects to EP, declares a
      zenoh-ext AdvancedPublisher with a one-sample cache, sample miss detection (sporadic
      heartbeats) and publisher detection on the rmw_zenoh
      key of the transient_local /tf_static and puts DIR/tf_static.cdr once (with the attachment),
      prints "ready", then puts DIR/tf_1.cdr and DIR/tf_2_be.cdr (reference.py tf) in turn on /tf
      every 50 ms until stdin closes.
"""
import json
import os
import struct
import sys
import threading
import time

import zenoh

from reference import marker_summary, pointcloud2_records

TF_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"
TF_KEY = "0/tf/tf2_msgs::msg::dds_::TFMessage_/" + TF_HASH
TF_STATIC_KEY = "0/tf_static/tf2_msgs::msg::dds_::TFMessage_/" + TF_HASH
PC2_KEY = "0/camera/depth/points/sensor_msgs::msg::dds_::PointCloud2_/RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5"


def session(ep, listen=False, mode="peer"):
    c = zenoh.Config()
    c.insert_json5("mode", json.dumps(mode))
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps([ep] if listen else []))
    c.insert_json5("connect/endpoints", json.dumps([] if listen else [ep]))
    return zenoh.open(c)


_say_lock = threading.Lock()


def say(**event):
    # Zenoh callbacks run on several threads: one whole line per event, never interleaved (print
    # writes the text and the newline separately, so two threads could merge their lines).
    line = json.dumps(event) + "\n"
    with _say_lock:
        sys.stdout.write(line)
        sys.stdout.flush()


def attachment(seq, gid=b"\x07" * 16):
    return struct.pack("<qqB", seq, time.time_ns(), 16) + gid


def listen_until_stdin_closes(s, subs):
    """Say which ROS graph tokens the session sees, then "ready"; serve the subscribers `subs`
    until stdin closes."""
    time.sleep(0.5)
    tokens = [str(r.ok.key_expr) for r in s.liveliness().get("@ros2_lv/**", timeout=2.0) if r.ok is not None]
    say(event="liveliness", tokens=tokens)
    say(event="ready")
    sys.stdin.read()
    for x in subs:
        x.undeclare()
    s.close()


def controller(ep, late, listen, client=False):
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    # Warm rosbags up (its first (de)serialisation of a type builds code) before saying ready, so the
    # first pose is decoded as fast as the later ones.
    T = ts.types
    warm = T["geometry_msgs/msg/PoseStamped"](
        header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="w"),
        pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
                                         orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)))
    ts.deserialize_cdr(bytes(ts.serialize_cdr(warm, "geometry_msgs/msg/PoseStamped")), "geometry_msgs/msg/PoseStamped")
    s = session(ep, listen, mode="client" if client else "peer")
    attempts = {}

    def on_pose(sample):
        att = sample.attachment.to_bytes() if sample.attachment is not None else b""
        ok = len(att) == 33 and att[16] == 16
        seq = struct.unpack_from("<q", att)[0] if ok else None
        m = ts.deserialize_cdr(sample.payload.to_bytes(), "geometry_msgs/msg/PoseStamped")
        p, q = m.pose.position, m.pose.orientation
        say(event="pose", key=str(sample.key_expr), attachment_ok=ok, sequence=seq,
            frame_id=m.header.frame_id, sec=m.header.stamp.sec, nanosec=m.header.stamp.nanosec,
            position=[p.x, p.y, p.z], orientation_xyzw=[q.x, q.y, q.z, q.w])

    def on_detail(sample):
        d = json.loads(sample.payload.to_bytes())
        say(event="detail", detail=d)
        gid = d["id"]
        attempts[gid] = attempts.get(gid, 0) + 1
        if late and attempts[gid] < 2:
            return
        ack = {"id": gid, "status": "accepted", "message": "queued for execution"}
        s.put("tograsp/grasp/ack", json.dumps(ack))
        say(event="ack", ack=ack)

    subs = [s.declare_subscriber("0/tograsp/grasp/geometry_msgs::msg::dds_::PoseStamped_/*", on_pose),
            s.declare_subscriber("tograsp/grasp/detail", on_detail)]
    listen_until_stdin_closes(s, subs)


def robot(ep):
    import numpy as np
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    s = session(ep)

    def att_ok(sample):
        att = sample.attachment.to_bytes() if sample.attachment is not None else b""
        return len(att) == 33 and att[16] == 16, att[17:] if len(att) == 33 else b""

    def on_poses(sample):
        ok, gid = att_ok(sample)
        m = ts.deserialize_cdr(sample.payload.to_bytes(), "geometry_msgs/msg/PoseArray")
        say(event="poses", attachment_ok=ok, gid=gid.hex(), frame_id=m.header.frame_id,
            sec=m.header.stamp.sec, nanosec=m.header.stamp.nanosec,
            positions=[[p.position.x, p.position.y, p.position.z] for p in m.poses])

    def on_heatmap(sample):
        ok, gid = att_ok(sample)
        m = ts.deserialize_cdr(sample.payload.to_bytes(), "sensor_msgs/msg/PointCloud2")
        rec = pointcloud2_records(m)
        heat = rec["intensity"].astype(float) if "intensity" in rec.dtype.names else np.zeros(0)
        say(event="heatmap", attachment_ok=ok, gid=gid.hex(), frame_id=m.header.frame_id,
            sec=m.header.stamp.sec, nanosec=m.header.stamp.nanosec,
            fields=[f.name for f in m.fields], points=int(m.height * m.width),
            heat_min=float(heat.min()) if heat.size else None,
            heat_max=float(heat.max()) if heat.size else None,
            z_min=float(rec["z"].min()), z_max=float(rec["z"].max()))

    def on_markers(sample):
        ok, gid = att_ok(sample)
        m = ts.deserialize_cdr(sample.payload.to_bytes(), "visualization_msgs/msg/MarkerArray")
        say(event="markers", attachment_ok=ok, gid=gid.hex(), markers=marker_summary(m))

    subs = [s.declare_subscriber("0/tograsp/grasps/geometry_msgs::msg::dds_::PoseArray_/*", on_poses),
            s.declare_subscriber("0/tograsp/heatmap/sensor_msgs::msg::dds_::PointCloud2_/*", on_heatmap),
            s.declare_subscriber("0/tograsp/markers/visualization_msgs::msg::dds_::MarkerArray_/*", on_markers)]
    listen_until_stdin_closes(s, subs)


def router(ep):
    s = session(ep, listen=True, mode="router")
    print("ready", flush=True)
    sys.stdin.read()
    s.close()


def camera(ep, d, count, client):
    s = session(ep, mode="client" if client else "peer")
    time.sleep(0.5)
    frames = [open(os.path.join(d, f), "rb").read() for f in ("cloud_le.cdr", "cloud_be.cdr")]
    pub = s.declare_publisher(PC2_KEY)
    for i in range(count):
        pub.put(frames[i % 2], attachment=attachment(i + 1))
        time.sleep(0.05)
    time.sleep(0.3)
    print(f"sent {count}", flush=True)
    s.close()


def tf_robot(ep, d):
    import zenoh.ext
    s = session(ep)
    read = lambda name: open(os.path.join(d, name), "rb").read()
    # As rmw_zenoh declares a reliable transient_local publisher: a cache of the QoS depth, sample
    # miss detection with sporadic heartbeats, and publisher detection.
    latched = zenoh.ext.declare_advanced_publisher(
        s, TF_STATIC_KEY, cache=zenoh.ext.CacheConfig(max_samples=1),
        sample_miss_detection=zenoh.ext.MissDetectionConfig(sporadic_heartbeat=1.0),
        publisher_detection=True)
    latched.put(read("tf_static.cdr"), attachment=attachment(1))
    moving = s.declare_publisher(TF_KEY)
    samples = [read("tf_1.cdr"), read("tf_2_be.cdr")]
    print("ready", flush=True)
    done = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), done.set()), daemon=True).start()
    seq = 0
    while not done.wait(0.05):
        seq += 1
        moving.put(samples[seq % 2], attachment=attachment(seq))
    latched.undeclare()
    moving.undeclare()
    s.close()


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "controller":
        controller(sys.argv[2], "--late" in sys.argv, "--listen" in sys.argv, "--client" in sys.argv)
    elif cmd == "camera":
        camera(sys.argv[2], sys.argv[3], int(sys.argv[4]), "--client" in sys.argv)
    elif cmd == "robot":
        robot(sys.argv[2])
    elif cmd == "tf-robot":
        tf_robot(sys.argv[2], sys.argv[3])
    elif cmd == "router":
        router(sys.argv[2])
    else:
        sys.exit(f"unknown command {cmd}")
