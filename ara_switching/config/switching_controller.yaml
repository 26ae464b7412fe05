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
    # --- mobile transformation: the coverage lanes (ara_mobile.coverage), each ending short of every
    #     edge of the standing surface perception measures (standing_edge_distance)
    speed: 0.05                  # [m/s] cruise speed sent with track_path
    coverage:
      length: 3.0                # [m] longest lane along the start heading (the prior extent of the steel)
      width: 0.0                 # [m] lanes to the left (0 = a single lane: the sides are not measured)
      lane_spacing: 0.25         # [m]
      step: 0.05                 # [m] between path points
    # --- the approach step: a foothold the arm reaches only after a straight drive (approach_distance)
    approach:
      speed: 0.02                # [m/s]
      tolerance_m: 0.01          # [m] approach_distance up to this counts as reachable now
      front_wheel_offset_m: 0.17 # [m] front wheel contacts ahead of base_link
      front_toe_offset_m: 0.205  # [m] the front foot's toe ahead of base_link: bounds the room to a rising surface
      rise_tilt_deg: 30.0        # [deg] a target plane tilted more than this rises ahead (a wall)
      rise_height_m: 0.01        # [m] a target plane higher than this above the standing one rises ahead
      edge_margin_m: 0.01        # [m] the front wheels stop at least this short of a measured edge
      max_distance_m: 1.0        # [m] a longer approach -> HOLD
      max_count: 2               # approaches in a row (each followed by a fresh ASSESS) before HOLD
      debounce: 2                # bad assessments in a row while approaching -> HOLD
      stall_s: 4.0               # [s] no odometry progress while approaching -> HOLD
      overrun_m: 0.03            # [m] driven beyond the approach distance -> HOLD
      creep_min_m: 0.03          # [m] a HOLD verdict with more room than this to the edge keeps driving
