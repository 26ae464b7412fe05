# --sim only: the simulated camera sits where ara_sim/config/sim_world.yaml puts it, not where the
# real robot's camera is; perception must use the same extrinsic (p_base = R p_cam + t).
surface_assessor:
  ros__parameters:
    camera_to_base:
      translation: [0.25, 0.0, 0.40]                           # [m]
      rotation: [-0.6272114, 0.6272114, -0.3265056, 0.3265056]  # [qx, qy, qz, qw]: ahead, 35 deg down
