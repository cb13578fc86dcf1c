"""Independent reference peers for tograsp's tests.

Nothing here is tograsp code: it drives scikit-learn, NumPy, h5py, plyfile and pypcd4 so the Rust
tests can compare against implementations this project did not write.

  reference.py metrics            stdin: [{"truth": [0/1...], "score": [...]}, ...]
                                  stdout: [{"ap": .., "auc": .., "aiou": ..}, ...] (sklearn + numpy)
  reference.py write-clouds DIR   writes the same random cloud (with NaN rows) in PLY ascii/LE/BE
                                  (plyfile), PCD ascii/binary/binary_compressed (pypcd4), NPY f4/f8/
                                  Fortran (numpy) and XYZ (numpy.savetxt); DIR/expected.json holds
                                  the finite points and colours
  reference.py load FILE          stdout: {"n": .., "sum": [..], "min": [..], "max": [..]} of the
                                  finite points, read by numpy (.xyz) or pypcd4 (.pcd)
  reference.py h5 FILE DATASET    stdout: the dataset as a flat JSON list (h5py)
  reference.py pointcloud2 DIR    writes sensor_msgs/PointCloud2 CDR files serialised by rosbags
                                  (ROS 2 Jazzy types): cloud_le.cdr / cloud_be.cdr (organised 4x50,
                                  x y z f32 + padding + packed rgb, NaN rows, row padding), and
                                  DIR/expected.json with the finite points, colours and header
  reference.py tf DIR             writes tf2_msgs/TFMessage CDR serialised by rosbags: a wrist camera's
                                  chain (static links in tf_static.cdr, a moving joint sampled twice in
                                  tf_1.cdr and tf_2_be.cdr, big endian), and DIR/expected.json with the
                                  camera's pose in `world` at stamps between, by scipy (Rotation, Slerp)
  reference.py read-tf DIR        deserialises the bridge's TFMessage files with rosbags; prints their
                                  transforms and the Jazzy RIHS01 hash
"""
import json
import sys

import numpy as np


def metrics():
    from sklearn.metrics import average_precision_score, roc_auc_score

    out = []
    for case in json.load(sys.stdin):
        t = np.asarray(case["truth"], dtype=int)
        s = np.asarray(case["score"], dtype=np.float32)
        ious = []
        for thre in np.linspace(0, 1, 20):
            m = (s >= thre).astype(int)
            ious.append(np.sum(m & t) / np.sum(m | t))
        out.append({
            "ap": float(average_precision_score(t, s)),
            "auc": float(roc_auc_score(t, s)),
            "aiou": float(np.mean(ious)),
        })
    json.dump(out, sys.stdout)


def write_clouds(d):
    import os
    from plyfile import PlyData, PlyElement
    from pypcd4 import Encoding, PointCloud

    rng = np.random.default_rng(7)
    n = 500
    # Coarse values repeat, so LZF can compress them (pypcd4 falls back to binary otherwise).
    xyz = (np.round(rng.normal(size=(n, 3)) * 8) / 8).astype(np.float32)
    xyz[::50, 1] = np.nan
    rgb = rng.integers(0, 256, size=(n, 3), dtype=np.uint8)
    finite = np.all(np.isfinite(xyz), axis=1)
    os.makedirs(d, exist_ok=True)
    json.dump({"points": xyz[finite].tolist(), "colors": rgb[finite].tolist()},
              open(os.path.join(d, "expected.json"), "w"))

    v = np.empty(n, dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("nx", "f4"),
                           ("red", "u1"), ("green", "u1"), ("blue", "u1")])
    v["x"], v["y"], v["z"] = xyz.T
    v["nx"] = 1.0
    v["red"], v["green"], v["blue"] = rgb.T
    face = np.array([([0, 1, 2],)], dtype=[("vertex_indices", "i4", (3,))])
    for name, text, order in [("ascii", True, "="), ("le", False, "<"), ("be", False, ">")]:
        PlyData([PlyElement.describe(v, "vertex"), PlyElement.describe(face, "face")],
                text=text, byte_order=order).write(os.path.join(d, f"cloud_{name}.ply"))

    packed = PointCloud.encode_rgb(rgb)
    pc = PointCloud.from_xyzrgb_points(np.column_stack([xyz, packed]).astype(np.float32)) \
        if hasattr(PointCloud, "from_xyzrgb_points") else None
    if pc is None:
        raise SystemExit("pypcd4 lacks from_xyzrgb_points")
    for enc in [Encoding.ASCII, Encoding.BINARY, Encoding.BINARY_COMPRESSED]:
        path = os.path.join(d, f"cloud_{enc.value}.pcd")
        pc.save(path, encoding=enc)
        if f"DATA {enc.value}\n".encode() not in open(path, "rb").read(400):
            raise SystemExit(f"pypcd4 did not write {enc.value}")

    np.save(os.path.join(d, "cloud_f4.npy"), xyz)
    np.save(os.path.join(d, "cloud_f8.npy"), xyz.astype(np.float64))
    np.save(os.path.join(d, "cloud_fortran.npy"), np.asfortranarray(np.column_stack([xyz, xyz[:, :1]])))
    np.savetxt(os.path.join(d, "cloud.xyz"), xyz, fmt="%.9g")


def load(path):
    if path.endswith(".pcd"):
        from pypcd4 import PointCloud
        pts = PointCloud.from_path(path).numpy(("x", "y", "z")).astype(np.float64)
    else:
        pts = np.loadtxt(path, dtype=np.float64, usecols=(0, 1, 2), ndmin=2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    json.dump({"n": int(len(pts)), "sum": pts.sum(0).tolist(), "min": pts.min(0).tolist(),
               "max": pts.max(0).tolist()}, sys.stdout)


def h5(path, name):
    import h5py
    json.dump(np.asarray(h5py.File(path, "r")[name]).astype(float).ravel().tolist(), sys.stdout)


def pointcloud2(d):
    import os
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types
    rng = np.random.default_rng(3)
    h, w = 4, 50
    xyz = rng.normal(size=(h, w, 3)).astype(np.float32)
    xyz[1, ::7, :] = np.nan
    rgb = rng.integers(0, 256, size=(h, w, 3), dtype=np.uint32)
    packed = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    point_step, row_pad = 20, 8  # x y z at 0 4 8, 4 bytes padding, rgb at 16
    row_step = w * point_step + row_pad
    fields = [T["sensor_msgs/msg/PointField"](name=n, offset=o, datatype=dt, count=1)
              for n, o, dt in [("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("rgb", 16, 6)]]
    os.makedirs(d, exist_ok=True)
    for name, big in [("le", False), ("be", True)]:
        order = ">" if big else "<"
        data = bytearray()
        for r in range(h):
            for c in range(w):
                data += xyz[r, c].astype(order + "f4").tobytes()
                data += b"\0" * 4
                data += np.array(packed[r, c], dtype=order + "u4").tobytes()
            data += b"\xaa" * row_pad
        msg = T["sensor_msgs/msg/PointCloud2"](
            header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=1700000000, nanosec=42),
                                            frame_id="camera_depth_optical_frame"),
            height=h, width=w, fields=fields, is_bigendian=big, point_step=point_step,
            row_step=row_step, data=np.frombuffer(bytes(data), dtype=np.uint8), is_dense=False)
        raw = bytes(ts.serialize_cdr(msg, "sensor_msgs/msg/PointCloud2", little_endian=not big))
        open(os.path.join(d, f"cloud_{name}.cdr"), "wb").write(raw)
    flat, cols = xyz.reshape(-1, 3), rgb.reshape(-1, 3)
    finite = np.all(np.isfinite(flat), axis=1)
    json.dump({"points": flat[finite].tolist(), "colors": cols[finite].tolist(),
               "frame_id": "camera_depth_optical_frame", "sec": 1700000000, "nanosec": 42},
              open(os.path.join(d, "expected.json"), "w"))


def pointcloud2_records(m):
    """A deserialised PointCloud2's points as a NumPy record array, one field per PointField."""
    order = ">" if m.is_bigendian else "<"
    kinds = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
    dtype = np.dtype({"names": [x.name for x in m.fields],
                      "formats": [order + kinds[x.datatype] for x in m.fields],
                      "offsets": [x.offset for x in m.fields], "itemsize": m.point_step})
    return np.frombuffer(bytes(m.data), dtype=dtype, count=m.height * m.width)


def read_clouds(d):
    """Deserialise the bridge's PointCloud2 files with rosbags and read their fields with numpy:
    the header, the field names, x y z and, where present, rgb (unpacked) and intensity."""
    import os
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    out = {}
    for f in sorted(os.listdir(d)):
        m = ts.deserialize_cdr(open(os.path.join(d, f), "rb").read(), "sensor_msgs/msg/PointCloud2")
        order = ">" if m.is_bigendian else "<"
        rec = pointcloud2_records(m)
        names = [x.name for x in m.fields]
        entry = {"frame_id": m.header.frame_id, "sec": m.header.stamp.sec, "nanosec": m.header.stamp.nanosec,
                 "fields": names, "height": m.height, "width": m.width,
                 "points": np.stack([rec["x"], rec["y"], rec["z"]], axis=1).astype(float).tolist()}
        if "rgb" in names:
            packed = rec["rgb"].view(order + "u4")
            entry["colors"] = np.stack([(packed >> 16) & 255, (packed >> 8) & 255, packed & 255], axis=1).tolist()
        if "intensity" in names:
            entry["intensity"] = rec["intensity"].astype(float).tolist()
        out[f] = entry
    json.dump(out, sys.stdout)


def marker_summary(m):
    """What a test checks of a deserialised MarkerArray: each marker's fields, points flattened."""
    return [{"ns": k.ns, "id": k.id, "type": k.type, "action": k.action, "frame_id": k.header.frame_id,
             "sec": k.header.stamp.sec, "nanosec": k.header.stamp.nanosec,
             "pose": [k.pose.position.x, k.pose.position.y, k.pose.position.z, k.pose.orientation.x,
                      k.pose.orientation.y, k.pose.orientation.z, k.pose.orientation.w],
             "scale": [k.scale.x, k.scale.y, k.scale.z], "color": [k.color.r, k.color.g, k.color.b, k.color.a],
             "points": [[p.x, p.y, p.z] for p in k.points], "text": k.text} for k in m.markers]


def read_markers(d):
    """Deserialise the bridge's MarkerArray files with rosbags (`humble_*` with the Humble types,
    the rest with Jazzy's) and print their markers, and the Jazzy RIHS01 hash rosbags computes."""
    import os
    from rosbags.typesys import Stores, get_typestore

    stores = {"humble": get_typestore(Stores.ROS2_HUMBLE), "jazzy": get_typestore(Stores.ROS2_JAZZY)}
    out = {"hash": stores["jazzy"].hash_rihs01("visualization_msgs/msg/MarkerArray")}
    for f in sorted(os.listdir(d)):
        ts = stores["humble" if f.startswith("humble_") else "jazzy"]
        m = ts.deserialize_cdr(open(os.path.join(d, f), "rb").read(), "visualization_msgs/msg/MarkerArray")
        out[f] = marker_summary(m)
    json.dump(out, sys.stdout)


def _pose_types():
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    return ts, ts.types


POSES = [[0.1 * k, -0.2 + 0.01 * k, 0.35, 0.0, 0.0, float(np.sin(0.1 * k)), float(np.cos(0.1 * k))] for k in range(5)]


def poses(d):
    """PoseStamped (both byte orders) and PoseArray serialised by rosbags, with the values."""
    import os
    ts, T = _pose_types()
    os.makedirs(d, exist_ok=True)
    hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=1700000001, nanosec=99),
                                   frame_id="camera_color_optical_frame")
    mk = lambda v: T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=v[0], y=v[1], z=v[2]),
        orientation=T["geometry_msgs/msg/Quaternion"](x=v[3], y=v[4], z=v[5], w=v[6]))
    for name, little in [("le", True), ("be", False)]:
        msg = T["geometry_msgs/msg/PoseStamped"](header=hdr, pose=mk(POSES[1]))
        raw = bytes(ts.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped", little_endian=little))
        open(os.path.join(d, f"stamped_{name}.cdr"), "wb").write(raw)
    arr = T["geometry_msgs/msg/PoseArray"](header=hdr, poses=[mk(v) for v in POSES])
    open(os.path.join(d, "array_le.cdr"), "wb").write(bytes(ts.serialize_cdr(arr, "geometry_msgs/msg/PoseArray")))
    json.dump({"points": [], "colors": [], "frame_id": "camera_color_optical_frame", "sec": 1700000001,
               "nanosec": 99, "stamped": POSES[1], "array": POSES}, open(os.path.join(d, "expected.json"), "w"))


def read_poses(d):
    """Deserialise the bridge's PoseStamped / PoseArray files with rosbags and print their values."""
    import os
    ts, _ = _pose_types()
    out = {}
    flat = lambda p: [p.position.x, p.position.y, p.position.z,
                      p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]
    for f in sorted(os.listdir(d)):
        raw = open(os.path.join(d, f), "rb").read()
        if f.startswith("ours_stamped"):
            m = ts.deserialize_cdr(raw, "geometry_msgs/msg/PoseStamped")
            out[f] = {"frame_id": m.header.frame_id, "sec": m.header.stamp.sec,
                      "nanosec": m.header.stamp.nanosec, "pose": flat(m.pose)}
        elif f.startswith("ours_array"):
            m = ts.deserialize_cdr(raw, "geometry_msgs/msg/PoseArray")
            out[f] = {"frame_id": m.header.frame_id, "poses": [flat(p) for p in m.poses]}
    json.dump(out, sys.stdout)


def _transform(T, parent, child, sec, nanosec, xyz, xyzw):
    return T["geometry_msgs/msg/TransformStamped"](
        header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                        frame_id=parent),
        child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=xyz[0], y=xyz[1], z=xyz[2]),
            rotation=T["geometry_msgs/msg/Quaternion"](x=xyzw[0], y=xyzw[1], z=xyzw[2], w=xyzw[3])))


def tf(d):
    """A wrist camera's transforms as rosbags serialises them, and where scipy puts the camera."""
    import os
    from scipy.spatial.transform import Rotation, Slerp
    ts, T = _pose_types()
    os.makedirs(d, exist_ok=True)
    rng = np.random.default_rng(7)
    rot = lambda: Rotation.random(random_state=rng)
    # Static: world -> panda_link0, panda_link1 -> panda_hand, panda_hand -> camera_optical.
    static = [("world", "panda_link0", rng.uniform(-1, 1, 3), rot()),
              ("panda_link1", "panda_hand", rng.uniform(-0.5, 0.5, 3), rot()),
              ("/panda_hand", "camera_optical", rng.uniform(-0.1, 0.1, 3), rot())]
    sec = 1700000000
    # The joint panda_link0 -> panda_link1 at sec + 0.25 s and sec + 0.75 s.
    stamps = [(sec, 250_000_000), (sec, 750_000_000)]
    joint = [(rng.uniform(-0.5, 0.5, 3), rot()) for _ in stamps]
    msg = lambda items: T["tf2_msgs/msg/TFMessage"](transforms=items)
    st = msg([_transform(T, p, c, sec, 0, list(map(float, x)), list(map(float, r.as_quat()))) for p, c, x, r in static])
    open(os.path.join(d, "tf_static.cdr"), "wb").write(bytes(ts.serialize_cdr(st, "tf2_msgs/msg/TFMessage")))
    for name, little, (s_, ns), (x, r) in [("tf_1.cdr", True, stamps[0], joint[0]),
                                           ("tf_2_be.cdr", False, stamps[1], joint[1])]:
        m = msg([_transform(T, "panda_link0", "panda_link1", s_, ns, list(map(float, x)), list(map(float, r.as_quat())))])
        open(os.path.join(d, name), "wb").write(bytes(ts.serialize_cdr(m, "tf2_msgs/msg/TFMessage", little_endian=little)))
    # The camera in world: world<-link0 * link0<-link1(t) * link1<-hand * hand<-camera.
    slerp = Slerp([0.25, 0.75], Rotation.concatenate([r for _, r in joint]))
    out = []
    for f in [0.25, 0.4, 0.5, 0.75]:
        s = (f - 0.25) / 0.5
        x_j = (1 - s) * joint[0][0] + s * joint[1][0]
        r_j = slerp([f])[0]
        chain = [(static[0][2], static[0][3]), (x_j, r_j), (static[1][2], static[1][3]), (static[2][2], static[2][3])]
        x, r = np.zeros(3), Rotation.identity()
        for xi, ri in chain:
            x, r = x + r.apply(xi), r * ri
        out.append({"stamp_ns": sec * 1_000_000_000 + int(round(f * 1e9)),
                    "position": list(map(float, x)), "orientation_xyzw": list(map(float, r.as_quat()))})
    json.dump({"points": [], "colors": [], "queries": out}, open(os.path.join(d, "expected.json"), "w"))


def read_tf(d):
    """Deserialise the bridge's TFMessage files with rosbags and print their transforms."""
    import os
    ts, _ = _pose_types()
    out = {"hash": ts.hash_rihs01("tf2_msgs/msg/TFMessage")}
    for f in sorted(os.listdir(d)):
        m = ts.deserialize_cdr(open(os.path.join(d, f), "rb").read(), "tf2_msgs/msg/TFMessage")
        out[f] = [{"frame_id": t.header.frame_id, "sec": t.header.stamp.sec, "nanosec": t.header.stamp.nanosec,
                   "child_frame_id": t.child_frame_id,
                   "transform": [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z,
                                 t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
                                 t.transform.rotation.w]} for t in m.transforms]
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "metrics":
        metrics()
    elif cmd == "write-clouds":
        write_clouds(sys.argv[2])
    elif cmd == "load":
        load(sys.argv[2])
    elif cmd == "pointcloud2":
        pointcloud2(sys.argv[2])
    elif cmd == "read-clouds":
        read_clouds(sys.argv[2])
    elif cmd == "read-markers":
        read_markers(sys.argv[2])
    elif cmd == "poses":
        poses(sys.argv[2])
    elif cmd == "read-poses":
        read_poses(sys.argv[2])
    elif cmd == "tf":
        tf(sys.argv[2])
    elif cmd == "read-tf":
        read_tf(sys.argv[2])
    elif cmd == "h5":
        h5(sys.argv[2], sys.argv[3])
    else:
        raise SystemExit(f"unknown command {cmd}")
