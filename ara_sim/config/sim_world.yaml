sim_world:
  ros__parameters:
    # --- world -----------------------------------------------------------------------------------
    world_file: two_slabs            # a path, or a shipped world: two_slabs | step_down | ibeam
    world_frame: world               # frame of ground_truth_pose / set_base_pose
    camera_frame: camera_depth_optical_frame

    # --- camera (ASUS Xtion Pro Live-like) ------------------------------------------------------
    camera:
      rate_hz: 5.0                   # [Hz]
      width: 640                     # [px]
      height: 480                    # [px]
      fx: 570.3                      # [px]
      fy: 570.3                      # [px]
      cx: 319.5                      # [px]
      cy: 239.5                      # [px]
      seed: -1                       # noise seed, -1 = random
      noise:
        axial_coefficient: 1.425e-3  # [1/m] depth sigma = k * z^2
        dropout_probability: 0.005   # fraction of random missing pixels
        min_range: 0.35              # [m]
        max_range: 3.5               # [m]
        max_incidence_deg: 80.0      # [deg] grazing limit
        shadow_jump: 0.04            # [m] depth step that shadows the far pixel, 0 = off
        rgb_noise: 2.0               # colour noise sigma [levels 0-255]

    # --- extrinsic: camera optical frame -> base_link, p_base = R p_cam + t (same names as perception)
    camera_to_base:
      translation: [0.25, 0.0, 0.40]                          # [m]
      rotation: [-0.6272114, 0.6272114, -0.3265056, 0.3265056]  # [qx, qy, qz, qw]: ahead, 35 deg down

    # --- base: wheel plant --------------------------------------------------------------------
    base:
      rate_hz: 50.0                  # [Hz] integration rate
      track_width: 0.30              # [m] as ara_magnet (bridge and fake Arduino plant)
      wheel_radius: 0.05             # [m]
      max_wheel_speed: 0.60          # [m/s] rim speed (the plant's 12 rad/s)
      motor_time_constant: 0.05      # [s] (unused with wheel_joint_states: the Arduino's plant has its own motors)
      foot_offset: 0.17              # [m] wheels of each foot ahead of / behind base_link
      teleport_tolerance: 0.03       # [m] set_base_pose distance to a surface plane
      teleport_max_tilt_deg: 15.0    # [deg]
    drive:
      source: cmd_vel                # cmd_vel | wheel_joint_states | none
      cmd_timeout: 0.5               # [s] stale cmd_vel / wheel_joint_states stops the wheels
      touched_gap_mm: 0.5            # [mm] an array closer than this blocks the wheels
                                     #      (wheel_joint_states: from magnet_state)

    # --- arm ------------------------------------------------------------------------------------
    arm:
      # home_positions: [...]        # [rad] the folded arm, joint_states order: wheels lock away from it.
      #                              # Not set = never lock (an empty list cannot be typed in a params file).
      home_tolerance: 0.05           # [rad]

    ground_truth_rate_hz: 20.0       # [Hz]
