# --sim only: the simulated camera's mount (sim_world.yaml), for the live view's camera frame.
live_view:
  ros__parameters:
    camera_to_base:
      translation: [0.03, 0.0, 0.60]                           # [m]
      rotation: [-0.664463, 0.664463, -0.2418448, 0.2418448]    # [qx, qy, qz, qw]
