# --sim only: the simulated camera renders 640 x 480 depth on the CPU at 5 Hz (a real one streams
# 30 Hz), and perception shares those cores: 0.5 s is 2.5 frames there, so one slow frame would
# hold the robot. The real robot keeps the 0.5 s of the package's file.
switching_controller:
  ros__parameters:
    perception_timeout_s: 1.5    # [s]
