inspector:
  ros__parameters:
    # --- model
    model_path: ""             # model file; "" = the model shipped in the package (read-only)
    threads: 1                 # torch CPU threads for inference (read-only)
    # --- post-processing
    threshold: 0.5             # rust probability above which a pixel is corroded [0.01, 0.99]
    min_region_px: 20          # [px at 640x480] smaller regions are dropped (bolt-hole glints, noise)
    max_regions: 32            # most regions listed per defect_summary (0 = all)
    # --- robot pose at capture time
    odom_tolerance_s: 0.25     # [s] largest gap between image stamp and odometry for a valid pose
    odom_history_s: 5.0        # [s] odometry history kept (read-only)
    # --- outputs
    publish_overlay: true      # publish defect_overlay (rgb8)
    log_dir: "~/.ros/ara_inspection"   # inspection log folder (CSV + JSONL); "" = no log (read-only)
    save_overlays: false       # also write overlay PNGs of frames with rust into log_dir/overlays
    drop_report_s: 5.0         # [s] period of the "dropped frames" warning
    image_reliability: "reliable"   # image QoS: reliable | best_effort (sensor-data cameras) (read-only)
