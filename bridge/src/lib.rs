//! tograsp-bridge: the link between the robot and the browser.
//!
//! The bridge relays camera clouds from Zenoh (as ROS 2 publishes them through rmw_zenoh or
//! zenoh-bridge-ros2dds) to browsers and the operator's selected grasp back to the robot.
//!
//! The networking modules (the first five below, and `tf_in`, `robot`, `placer` and `streak`) need the default `net` feature; without it the
//! crate is only the wire formats and messages, as the fuzz targets use it.
//!
//! - [`session`]: the Zenoh session (peer or client, explicit endpoints, scouting off).
//! - [`camera`]: PointCloud2 in on the rmw_zenoh and zenoh-bridge-ros2dds keys, latest-only.
//! - [`server`]: the app and the browser websocket ([`ws_protocol`]), configured by [`config`].
//! - [`headless`]: the native pipeline on each camera cloud, ranked grasps out as PoseArray + JSON
//!   (feature `headless`).
//! - [`demo_camera`]: a cloud file played as a PointCloud2 camera.
//! - [`viser`]: viser 1.1.1's websocket, so the official viser client is a second operator view
//!   (its wire format and scene always; the endpoint with feature `headless`).
//! - [`grasp_out`]: the selected grasp out as PoseStamped + JSON detail, acknowledged by the
//!   controller, retried with the same id, never duplicated.
//! - [`robot_frame`]: the robot's base frame and the camera's pose in it (`[robot]`), so grasps
//!   go out in the frame the arm plans in.
//! - [`tf_buffer`]: the robot's transform tree from `/tf` and `/tf_static`, looked up at a stamp.
//! - [`tf_in`]: `/tf` and `/tf_static` in from Zenoh (late-joining included) into that tree.
//! - [`robot`]: `[robot]` at work: each cloud's camera pose, fixed or from `/tf`, remembered.
//! - [`placer`]: the relayed clouds placed on the robot off the relay's thread, each waiting for
//!   `/tf` in a queue of its own.
//! - [`streak`]: a run of failures logged when it starts and when it ends, not per cloud.
//!
//! The ROS 2 wire formats it speaks:
//!
//! - [`ros2::cdr`]: a bounds-checked CDR reader and writer (both byte orders, XCDR1 alignment).
//! - [`ros2::pointcloud2`]: `sensor_msgs/PointCloud2` → [`tograsp_core::PointCloud`] (any field
//!   layout and `point_step`, organised or not, NaN points dropped, `rgb`/`rgba` kept) and back.
//! - [`ros2::pose`]: `geometry_msgs/PoseStamped` and `PoseArray`, the grasps going to the robot.
//! - [`ros2::tf`]: `tf2_msgs/TFMessage`, the robot's transforms.
//! - [`ros2::rmw`]: rmw_zenoh key expressions and sample attachments, zenoh-bridge-ros2dds keys.

#[cfg(feature = "net")]
pub mod camera;
#[cfg(feature = "net")]
pub mod config;
#[cfg(feature = "net")]
pub mod demo_camera;
#[cfg(feature = "net")]
pub mod grasp_out;
#[cfg(feature = "headless")]
pub mod headless;
#[cfg(feature = "net")]
pub mod placer;
#[cfg(feature = "net")]
pub mod robot;
pub mod robot_frame;
pub mod ros2;
pub mod selection;
#[cfg(feature = "net")]
pub mod server;
#[cfg(feature = "net")]
pub mod session;
#[cfg(feature = "net")]
pub mod streak;
pub mod tf_buffer;
#[cfg(feature = "net")]
pub mod tf_in;
pub mod viser;
pub mod ws_protocol;
