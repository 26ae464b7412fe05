arduino_bridge:
  ros__parameters:
    # --- serial link ---
    port: /tmp/ara_arduino          # device or symlink (ara-fake-arduino --link /tmp/ara_arduino)
    baud: 115200                    # [baud]
    reconnect_backoff_min: 0.1      # [s] first reconnect delay
    reconnect_backoff_max: 2.0      # [s] longest reconnect delay (doubles each failure)
    link_liveness_periods: 125.0    # [telemetry periods, 16 ms] silence -> link lost, reopened (2 s)
    # --- geometry ---
    wheel_radius: 0.05              # [m]
    track_width: 0.30               # [m] left-right wheel distance
    max_wheel_speed: 10.0           # [rad/s] twists scaled down to respect it
    # --- wheels ---
    cmd_vel_timeout: 0.5            # [s] older cmd_vel -> wheels stop
    wheel_refresh_period: 0.1       # [s] wheel command refresh, keeps the 0.25 s firmware watchdog fed
    # --- magnets ---
    magnet_timeout: 5.0             # [s] default wait for a mode to be reached
    telemetry_stale: 0.5            # [s] older telemetry -> the host interlock refuses releases
    magnet_kp: 40.0                 # [PWM/mm] distance PID, pushed to the firmware on connect (lab: 40)
    magnet_ki: 10.0                 # [PWM/(mm s)] (lab: 10)
    magnet_kd: 0.0                  # [PWM/(mm/s)] derivative on the measurement (lab: 0)
    magnet_tilt_kp: 60.0            # [PWM/mm] tilt correction from the side sensors' difference
    # --- outputs ---
    diagnostics_period: 1.0         # [s]
    imu_frame_id: base_link
