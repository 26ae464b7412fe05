marker_localizer:
  ros__parameters:
    # --- markers
    dictionary: DICT_4X4_50
    marker_length: 0.05          # [m] side of the black square
    marker_ids: [0]
    marker_poses: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]   # per id: x y z [m] qx qy qz qw (odom frame)
    # --- camera extrinsic: optical frame -> base_link, p_base = R p_cam + t (as ara_perception,
    #     ara_sim); default: ara_sim's camera, 0.40 m up, 0.25 m ahead, 45 deg down
    camera_to_base:
      translation: [0.25, 0.0, 0.40]                            # [m]
      rotation: [-0.6532815, 0.6532815, -0.2705981, 0.2705981]  # [qx, qy, qz, qw]
    # --- acceptance
    max_reprojection_error_px: 3.0   # [px]
    min_marker_side_px: 12.0         # [px]
    # --- solver: x, y, yaw of the base upright on the odom plane (the odometry is planar; a base
    #     off that plane gives no fix); false: 6-DOF PnP. Corners: contour | subpix | apriltag | none
    planar: true
    corner_refinement: contour
    frame_id: odom
