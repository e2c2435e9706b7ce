//! World model: height grid maps from mission declarations or ROS map_server files.
