//! tograsp-bridge: the link between the robot and the browser.
//!
//! The bridge relays camera clouds from Zenoh (as ROS 2 publishes them through rmw_zenoh or
//! zenoh-bridge-ros2dds) to browsers and the operator's selected grasp back to the robot. So far,
//! the ROS 2 wire formats it speaks:
//!
//! - [`ros2::cdr`]: a bounds-checked CDR reader and writer (both byte orders, XCDR1 alignment).
//! - [`ros2::pointcloud2`]: `sensor_msgs/PointCloud2` → [`tograsp_core::PointCloud`] (any field
//!   layout and `point_step`, organised or not, NaN points dropped, `rgb`/`rgba` kept) and back.
//! - [`ros2::pose`]: `geometry_msgs/PoseStamped` and `PoseArray`, the grasps going to the robot.
//! - [`ros2::rmw`]: rmw_zenoh key expressions and sample attachments, zenoh-bridge-ros2dds keys.

pub mod camera;
pub mod ros2;
