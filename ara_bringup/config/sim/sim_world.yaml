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
      source: cmd_vel                # cmd_vel | wheel_joint_states | none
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
      # The Xtion's 640 x 480 at 5 Hz (the package default). Before the Fast DDS profile
      # (scripts/fastdds_profile.xml: a 16 MB shared-memory segment) the 4.9 MB clouds went as UDP
      # fragments and best-effort readers lost most of them, so the demo ran at 320 x 240 / 3 Hz;
      # with it, the full mission succeeds at 640 x 480 (91 s at load 5, 2026-12-14).
      rate_hz: 5.0                   # [Hz]
      width: 640                     # [px]
      height: 480                    # [px]
      fx: 570.3                      # [px]
      fy: 570.3                      # [px]
      cx: 319.5                      # [px]
      cy: 239.5                      # [px]
