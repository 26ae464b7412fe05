inspector:
  ros__parameters:
    # --- model
    model_path: ""             # model file; "" = the model shipped in the package (read-only)
    threads: 1                 # torch CPU threads for inference (read-only)
    # --- registration: only pixels the depth puts on the steel are inspected
    require_depth: true        # pair each image with its registered cloud (points); false = whole images, no map (read-only)
    sync_slop_s: 0.05          # [s] largest image-cloud stamp difference of a pair
    camera_to_base:            # fixed extrinsic, p_base = R p_cam + t (as the surface assessor's) (read-only)
      translation: [0.10, 0.0, 0.50]                          # [m]
      rotation: [0.6830127, -0.6830127, 0.1830127, -0.1830127]  # [qx, qy, qz, qw]: 60 deg down
    registration:
      tolerance: 0.012         # [m] largest distance of a steel pixel's point from its plane
      max_depth: 1.2           # [m] farther pixels are not inspected
    marker_dictionary: "DICT_4X4_50"   # ArUco markers of this dictionary are stickers, not inspected; "" = none (read-only)
    # --- post-processing
    threshold: 0.5             # rust probability above which a pixel is corroded [0.01, 0.99]
    min_region_px: 20          # [px at 640x480] smaller regions are dropped (bolt-hole glints, noise)
    max_regions: 32            # most regions listed per defect_summary (0 = all)
    # --- defect map (defect_map, defect_markers, save_defect_map)
    map:
      threshold: 0.7           # rust probability for the map (see the README, "Defect map") [0.01, 0.999]
      merge_distance: 0.01     # [m] rust this close to a defect joins it (read-only)
      cell_size: 0.002         # [m] vote grid cell on the surfaces (read-only)
      min_vote: 0.5            # fraction of a cell's views that must call it rust (read-only)
      publish_period_s: 1.0    # [s] shortest period between defect_map messages
    # --- robot pose at capture time
    odom_tolerance_s: 0.25     # [s] largest gap between image stamp and odometry for a valid pose
    odom_history_s: 5.0        # [s] odometry history kept (read-only)
    # --- outputs
    publish_overlay: true      # publish defect_overlay (rgb8)
    log_dir: "~/.ros/ara_inspection"   # inspection log folder (CSV + JSONL); "" = no log (read-only)
    save_overlays: false       # also write overlay PNGs of frames with rust into log_dir/overlays
    drop_report_s: 5.0         # [s] period of the "dropped frames" warning
    image_reliability: "reliable"   # image QoS: reliable | best_effort (sensor-data cameras) (read-only)
