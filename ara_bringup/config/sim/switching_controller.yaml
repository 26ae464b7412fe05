# --sim only: the simulated camera renders depth on the CPU at 5 Hz (a real one streams 30 Hz), and
# perception, the inspector's network and the renderer share the same cores (two, on the
# development machine, with other jobs): there a cloud can take 1.5 s from capture to assessment
# and a few clouds in a row can be lost (measured: gaps of up to 3.9 s); the package's 0.5 s
# (2.5 frames) held the robot on the first slow frame. The real robot keeps the 0.5 s of the
# package's file. A camera that really stops (the demo's stale_clouds fault: one frame in 5 s)
# still ends in HOLD.
switching_controller:
  ros__parameters:
    perception_timeout_s: 4.0    # [s]
    # k = 3 clouds captured after the stop, at 2-3.5 s latency and ~0.7 Hz when the 2-core machine
    # is shared (measured on step_down): the package's 5 s timed out with 2 of 3 in hand
    assess_timeout_s: 12.0       # [s]
    magnet_timeout_s: 1.5        # [s] telemetry through the pty, bridge and DDS on a loaded CPU
    odom_timeout_s: 1.5          # [s]
    # Slower than the package's 0.05 m/s: the robot covers (speed x perception latency) between
    # the frame that shows the next surface and the stop, and the arm reaches a wall foothold
    # only from 0.41-0.50 m (two_slabs); at up to ~3 s latency on the shared CPU that is <= 9 cm.
    speed: 0.03                  # [m/s]
