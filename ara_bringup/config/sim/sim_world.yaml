# --sim only (ara-bringup --sim starts ara-fake-arduino on its own pty, and arduino_bridge on it:
# the magnets, their interlocks and the wheel telemetry go through the real bridge and protocol).
sim_world:
  ros__parameters:
    drive:
      # cmd_vel, not wheel_joint_states: the base integrating the fake plant's measured wheel
      # speeds (encoder quantisation, per-wheel noise) turned up to 21 deg over 0.87 m while
      # ara_mobile's odometry (gyro) read the heading as straight, so the wall came into view
      # rotated and off the arm's reach. With cmd_vel the sim's base and the fake plant both
      # follow the tracker's twist.
      source: cmd_vel                # cmd_vel | fake_arduino | wheel_joint_states | external | none
    jump:
      follow: true                   # a completed jump (robot_mode INCHWORM -> MOBILE) moves the base
      base_behind_front: 0.15        # [m] half the switching controller's rear_follow_offset_m
    camera_to_base:
      # The mission's camera mount (see ara_sim/README.md "The mission demo"): higher, further back
      # and steeper than ara_sim's default (0.60 m up, 0.03 m ahead of base_link, 50 deg down), so
      # that the robot drives on until the next surface is within the arm's reach before
      # perception stops it; perception gets the same extrinsic in surface_assessor.yaml here.
      translation: [0.03, 0.0, 0.60]                           # [m]
      rotation: [-0.664463, 0.664463, -0.2418448, 0.2418448]    # [qx, qy, qz, qw]: ahead, 50 deg down
    camera:
      # 3 Hz, not 5: perception assesses at most ~3 clouds/s on the shared 2-core machine, and the
      # frames it cannot take only cost the renderer and the transport CPU.
      rate_hz: 3.0                   # [Hz]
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
