# --sim only (ara-bringup --sim starts ara-fake-arduino on its own pty, and arduino_bridge on it):
# the simulated base follows the wheel speeds the bridge measures from the fake firmware's encoder
# counts, and locks while magnet_state reports an array touched, so the mission drives through
# the real bridge, serial protocol and magnet interlocks.
sim_world:
  ros__parameters:
    drive:
      source: wheel_joint_states     # cmd_vel | fake_arduino | wheel_joint_states | external | none
    jump:
      follow: true                   # a completed jump (robot_mode INCHWORM -> MOBILE) moves the base
      base_behind_front: 0.15        # [m] half the switching controller's rear_follow_offset_m
    camera_to_base:
      # The mission's camera mount (see ara_sim/README.md "The mission demo"): higher, further back
      # and steeper than ara_sim's default, so that the robot drives on until the next surface is
      # within the arm's reach (0.66 m from J1) before perception stops it; perception gets the
      # same extrinsic and depth window in surface_assessor.yaml here.
      translation: [0.0, 0.0, 0.60]                            # [m]
      rotation: [-0.664463, 0.664463, -0.2418448, 0.2418448]    # [qx, qy, qz, qw]: ahead, 50 deg down
    camera:
      # Half the Xtion's 640 x 480 (same field of view): a 640 x 480 cloud is 4.9 MB, and
      # perception reads clouds best effort (sensor-data QoS, as on the robot); on the shared
      # development machine most of those large, many-fragment samples were lost in transit, so
      # perception assessed one cloud in ~10 s. 320 x 240 (1.2 MB) still samples the steel at
      # 2.5 mm at 0.7 m, finer than perception's 5 mm voxels and foothold cells.
      width: 320                     # [px]
      height: 240                    # [px]
      fx: 285.15                     # [px]
      fy: 285.15                     # [px]
      cx: 159.5                      # [px]
      cy: 119.5                      # [px]
