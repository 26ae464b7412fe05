live_view:
  ros__parameters:
    # --- server (all read-only: restart to change)
    host: "127.0.0.1"          # listen address; "0.0.0.0" to serve other machines
    port: 8765                 # WebSocket port; 0 = any free port (logged)
    # --- what is forwarded
    max_cloud_points: 40000    # clouds decimated to at most this many points
    image_max_hz: 5.0          # [Hz] per image channel
    cloud_max_hz: 2.0          # [Hz]
    # --- robot model
    base_frame: "base_link"
    camera_to_base:            # p_base = R p_cam + t (as the surface assessor's)
      translation: [0.10, 0.0, 0.50]                          # [m]
      rotation: [0.6830127, -0.6830127, 0.1830127, -0.1830127]  # [qx, qy, qz, qw]
