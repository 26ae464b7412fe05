arm_driver:
  ros__parameters:
    # --- backend
    backend: sim                 # 'sim' (SimulatedArm) | 'dynamixel' (the servo bus on port, dynamixel_sdk)
    initial_positions: [-0.5946, 0.0, -1.0744, -0.4804, 0.0, -0.2064]   # [rad] sim: the mobile configuration
    # --- control loop
    rate_hz: 50.0                # [Hz] control + joint_states rate (dynamixel: one sync write + one sync read each)
    sim_speed: 1.0               # trajectory time per wall-clock second (tests; on the robot 1)
    # --- trajectory acceptance
    goal_tolerance: 0.01         # [rad] done when every joint is this close to the last point (servo bus: 0.002)
    start_tolerance: 0.05        # [rad] reject a trajectory starting farther from the arm
    # --- dynamixel bus (backend: dynamixel)
    port: /dev/ttyUSB0           # serial device of the servo bus (U2D2)
    baud: 1000000                # [baud]
    servo_model: pro_plus        # control table: config/dynamixel_<model>.yaml (pro_plus | x_series)
    servo_ids: [1, 2, 3, 4, 5, 6]            # per joint, URDF order
    servo_directions: [1, 1, 1, 1, 1, 1]     # +1 / -1 per joint
    zero_offsets: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # [rad] joint angle at servo tick 0
    comm_timeout_s: 0.5          # [s] no valid status for longer = fault (hold)
    reconnect_interval_s: 0.5    # [s] between tries to reopen a lost port
    limit_margin: 0.02           # [rad] a present position beyond the URDF limits by more = fault
    max_acceleration: 1.0        # [rad/s^2] servo profile acceleration (profile velocity: the URDF limit x 1.05)
