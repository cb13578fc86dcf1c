//! `visualization_msgs/MarkerArray` as CDR: the ranked grasps drawn as gripper wireframes, the
//! way RViz shows them. The array starts with a `DELETEALL` marker, so the previous detection's
//! grippers disappear, then one `LINE_LIST` marker per grasp: the gripper's stem, palm and fingers
//! (`tograsp_core::grasp::panda::wireframe`, opened to the grasp's width) in the grasp's pose,
//! coloured by its score on the app's heat scale (red is best).
//!
//! Humble's and Jazzy's `Marker` have the same fields (texture and mesh-file ones included; the
//! rosbags type stores of both say so), so one layout serves both distros.

use super::cdr::Writer;
use super::pointcloud2::Header;
use super::pose::Pose;
use tograsp_core::colormap::heat_color;
use tograsp_core::grasp::panda::wireframe;
use tograsp_core::grasp::Grasp;

/// rmw_zenoh's DDS type name of MarkerArray.
pub const MARKER_ARRAY_TYPE: &str = "visualization_msgs::msg::dds_::MarkerArray_";
/// RIHS01 hash of MarkerArray (ROS 2 Jazzy).
pub const MARKER_ARRAY_HASH: &str =
    "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf";

/// The namespace of the grasp markers.
pub const NAMESPACE: &str = "tograsp_grasps";
/// Line width of the gripper wireframes, metres.
pub const LINE_WIDTH: f64 = 0.002;

/// `Marker.type` LINE_LIST.
const LINE_LIST: i32 = 5;
/// `Marker.action` ADD.
const ADD: i32 = 0;
/// `Marker.action` DELETEALL.
const DELETE_ALL: i32 = 3;

/// One marker's content: what differs between the markers this module writes.
struct Marker<'a> {
    id: i32,
    action: i32,
    pose: Pose,
    rgba: [f32; 4],
    points: &'a [[f32; 3]],
}

impl Marker<'_> {
    fn write(&self, header: &Header, w: &mut Writer) {
        header.write(w);
        w.string(NAMESPACE);
        w.i32(self.id);
        w.i32(LINE_LIST);
        w.i32(self.action);
        self.pose.write(w);
        for v in [LINE_WIDTH, 0.0, 0.0] {
            w.f64(v);
        }
        for v in self.rgba {
            w.f32(v);
        }
        // lifetime (0: forever), frame_locked
        w.i32(0);
        w.u32(0);
        w.bool(false);
        w.u32(self.points.len() as u32);
        for p in self.points {
            for v in p {
                w.f64(f64::from(*v));
            }
        }
        // colors: none (the marker's colour holds for every line)
        w.u32(0);
        w.string(""); // texture_resource
        Header::default().write(w); // texture: sensor_msgs/CompressedImage
        w.string("");
        w.bytes(&[]);
        w.u32(0); // uv_coordinates
        w.string(""); // text
        w.string(""); // mesh_resource
        w.string(""); // mesh_file: filename, data
        w.bytes(&[]);
        w.bool(false); // mesh_use_embedded_materials
    }
}

/// The line list of a gripper opened to `width`: the wireframe's four segments, end to end.
pub fn gripper_lines(width: f32) -> Vec<[f32; 3]> {
    wireframe(width).iter().flatten().copied().collect()
}

/// Serialise the ranked `grasps` (best first) as a MarkerArray in `header`'s frame: a
/// `DELETEALL`, then grasp `i` as marker id `i`.
pub fn encode_marker_array(header: &Header, grasps: &[Grasp], big_endian: bool) -> Vec<u8> {
    let mut w = Writer::new(big_endian);
    w.u32(grasps.len() as u32 + 1);
    let identity = Pose {
        position: [0.0; 3],
        orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
    };
    Marker {
        id: 0,
        action: DELETE_ALL,
        pose: identity,
        rgba: [0.0; 4],
        points: &[],
    }
    .write(header, &mut w);
    for (i, g) in grasps.iter().enumerate() {
        let [r, gr, b] = heat_color(g.score).map(|c| f32::from(c) / 255.0);
        Marker {
            id: i as i32,
            action: ADD,
            pose: Pose::of_grasp(g),
            rgba: [r, gr, b, 1.0],
            points: &gripper_lines(g.width),
        }
        .write(header, &mut w);
    }
    w.finish()
}
