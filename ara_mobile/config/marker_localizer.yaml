marker_localizer:
  ros__parameters:
    # --- markers
    dictionary: DICT_4X4_50
    marker_length: 0.05          # [m] side of the black square
    marker_ids: [0]
    marker_poses: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]   # per id: x y z [m] qx qy qz qw (odom frame)
    # --- camera extrinsic: p_base = R p_cam + t (optical frame); default: 0.25 m up, looking
    #     down-forward at the surface 0.3 m ahead of the base
    camera_to_base: [0.05, 0.0, 0.25, -0.653281, 0.653281, -0.270598, 0.270598]   # tx ty tz [m] qx qy qz qw
    # --- acceptance
    max_reprojection_error_px: 3.0   # [px]
    min_marker_side_px: 12.0         # [px]
    frame_id: odom
