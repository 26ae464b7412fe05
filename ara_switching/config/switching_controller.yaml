switching_controller:
  ros__parameters:
    # --- debounce (the paper switches on a single value of S; one noisy cloud must not)
    debounce: 3                  # k consistent assessments, captured after the stop, to decide
    stop_debounce: 1             # non-drivable assessments in a row while driving before stopping
    # --- staleness: any input older than this -> HOLD (0 = check off)
    perception_timeout_s: 0.5    # [s] surface_assessment
    magnet_timeout_s: 0.5        # [s] magnet_state, each foot
    odom_timeout_s: 0.5          # [s] odom (while driving or assessing)
    assess_timeout_s: 5.0        # [s] no consistent decision while stopped -> HOLD
    tick_rate_hz: 20.0           # [Hz] staleness check rate (read-only)
    # --- HOLD and the jump
    hold_touch_magnets: true     # HOLD commands TOUCHED on every foot on a surface
    two_step_jump: true          # front foot onto the target, then the rear foot follows
    rear_follow_offset_m: 0.30   # [m] rear foot target behind the front foot (frame foot_front)
    foot_length_m: 0.28          # [m] perception's foot rectangle: the jump's free yaw keeps it within
    foot_width_m: 0.24           # [m]   the clearance perception measured (yaw <= clearance / half diagonal)
    magnet_timeout_service_s: 5.0  # [s] timeout_s of each set_magnet_mode request
    server_wait_s: 2.0           # [s] a goal waits this long for its action server, then fails
    # --- mobile transformation: the coverage path
    speed: 0.05                  # [m/s] cruise speed sent with track_path
    coverage:
      length: 1.0                # [m] along the start heading
      width: 0.5                 # [m] to the left (0 = a single lane)
      lane_spacing: 0.25         # [m]
      step: 0.05                 # [m] between path points
