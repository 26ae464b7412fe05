odometry:
  ros__parameters:
    # --- wheels (names as published by ara_magnet/arduino_bridge on wheel_joint_states)
    left_joints: [front_left_wheel, rear_left_wheel]     # mean angle = left side [rad]
    right_joints: [front_right_wheel, rear_right_wheel]
    wheel_radius: 0.05           # [m] (as ara_magnet and ara_sim)
    track_width: 0.30            # [m] left-right wheel distance (as ara_magnet)
    # --- IMU fusion
    gyro_weight: 1.0             # [-] 1: heading from the gyro (slip-free), 0: from the encoders
    gyro_timeout: 0.1            # [s] older gyro samples are not used
    # --- marker corrections (marker_pose from marker_localizer)
    use_markers: true
    marker_gain: 0.5             # [-] fraction of each fix's innovation applied
    marker_gate: 0.25            # [m] fixes further than this from the estimate are refused
    marker_yaw_gate: 0.5         # [rad]
    # --- frames
    odom_frame: odom
    base_frame: base_link
