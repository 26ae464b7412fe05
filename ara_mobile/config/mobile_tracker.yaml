mobile_tracker:
  ros__parameters:
    # --- loop and safety
    control_rate: 50.0           # [Hz] control loop (read-only)
    odom_timeout: 0.2            # [s] older odometry stops the wheels
    odom_abort_timeout: 2.0      # [s] odometry stale this long aborts the goal
    goal_time_factor: 3.0        # [-] abort after factor * length / speed + margin
    goal_time_margin: 30.0       # [s]
    default_speed: 0.1           # [m/s] used when a goal gives speed 0
    frame_id: odom               # paths and odometry must be in this frame
    start_enabled: true          # accept goals without an enable call first (read-only)
    feedback_rate: 10.0          # [Hz] action feedback
    # --- robot and limits (mixer)
    track_width: 0.30            # [m] wheel separation (as ara_magnet)
    max_wheel_speed: 0.30        # [m/s] per wheel; both wheels scaled together (curvature kept)
    max_speed: 0.25              # [m/s] body speed; faster goals are refused
    max_yaw_rate: 1.5            # [rad/s]
    # --- tracking point (paper: discrete tracking positions along the trajectory)
    lookahead_time: 0.3          # [s] the point leads the robot's projection by speed * this
    min_lookahead: 0.03          # [m] ... at least
    # --- loop 1: distance to the tracking point -> speed
    distance_kp: 4.0             # [1/s]
    distance_ki: 0.5             # [1/s^2]
    distance_kd: 0.0             # [-]
    distance_i_limit: 0.05       # [m/s] integral clamp (anti-windup)
    # --- loop 2: heading error atan2(y_r - y_c, x_r - x_c) - phi_c -> yaw rate
    heading_kp: 6.5              # [1/s] (about 2 / lookahead_time: exact on circles)
    heading_ki: 0.0              # [1/s^2] 0: an integral on this error biases curves (README)
    heading_kd: 0.1              # [-]
    heading_i_limit: 0.3         # [rad/s]
    # --- corners and arrival
    arrival_tolerance: 0.005     # [m] at the path end
    corner_tolerance: 0.008      # [m] a sharp corner counts as reached
    corner_angle: 0.61           # [rad] (35 deg) sharper turns: stop and turn on the spot
    turn_in_place_angle: 0.87    # [rad] (50 deg) heading error above which the robot rotates
    turn_exit_angle: 0.07        # [rad] (4 deg) ... until below this
    reverse_when_behind: false   # drive backwards to a point behind instead of turning
