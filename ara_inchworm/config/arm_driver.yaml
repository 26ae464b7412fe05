arm_driver:
  ros__parameters:
    # --- backend
    backend: sim                 # 'sim' (SimulatedArm); a Dynamixel backend implements ArmBackend
    initial_positions: [-0.5946, 0.0, -1.0744, -0.4804, 0.0, -0.2064]   # [rad] the mobile configuration
    # --- control loop
    rate_hz: 50.0                # [Hz] control + joint_states rate
    sim_speed: 1.0               # simulated seconds per wall-clock second
    # --- trajectory acceptance
    goal_tolerance: 0.01         # [rad] done when every joint is this close to the last point
    start_tolerance: 0.05        # [rad] reject a trajectory starting farther from the arm
