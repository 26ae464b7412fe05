# --sim only: the simulated camera sits where ara_bringup/config/sim/sim_world.yaml puts it (the
# mission's mount: 0.60 m up, 0.03 m ahead of base_link, pitched 50 deg down), not where the real
# robot's camera is; perception must use the same extrinsic (p_base = R p_cam + t). The depth window is
# wider than the lab's 0.5-0.72 m because this camera looks down more steeply from higher up:
# 0.30-0.95 m holds the floor from 0.22 m ahead of base_link to the edge of the view, so the robot
# stops with the next surface about 0.5 m ahead (less by what it covers during perception's
# latency), where the arm reaches a foothold on it (0.41-0.50 m on two_slabs' wall), and sees
# the wall up to ~0.35 m high (a foothold centred ~0.19 m up).
surface_assessor:
  ros__parameters:
    camera_to_base:
      translation: [0.03, 0.0, 0.60]                           # [m]
      rotation: [-0.664463, 0.664463, -0.2418448, 0.2418448]    # [qx, qy, qz, qw]: ahead, 50 deg down
    passthrough:
      min: [-1.0, -1.0, 0.30]        # [m] box lower corner (camera optical frame)
      max: [1.0, 1.0, 0.95]          # [m] box upper corner
