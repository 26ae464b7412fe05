"""ARA mobile transformation: path tracking, odometry and marker localization."""
