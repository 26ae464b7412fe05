# --sim only: the simulated camera's mount (ara_bringup/config/sim/sim_world.yaml), so that the
# inspector projects its rust onto the steel from where the camera really is (p_base = R p_cam + t).
inspector:
  ros__parameters:
    camera_to_base:
      translation: [0.03, 0.0, 0.60]                           # [m]
      rotation: [-0.664463, 0.664463, -0.2418448, 0.2418448]    # [qx, qy, qz, qw]: ahead, 50 deg down
