"""ARA bringup: ara-bringup (the suite, one process per node), ara-record / ara-replay (rosbag2 mcap)."""
