//! ROS 2 wire formats: CDR and the messages the bridge speaks.

pub mod cdr;
pub mod marker;
pub mod pointcloud2;
pub mod pose;
pub mod rmw;
pub mod tf;
