inchworm_planner:
  ros__parameters:
    # --- sequence and frames
    sequence: two_step               # two_step (lead / follow goals of the switching controller) | full
    target_convention: surface_normal  # surface_normal: target z = surface normal | tip: z into the surface
    foot_separation: 0.22            # [m] feet distance in the mobile configuration (base_link targets)
    # --- planning
    ik_clock: cpu                    # cpu | wall: clock of the IK budgets (CPU time: a busy machine slows IK, never fails it)
    precontact_offset: 0.04          # [m] pre-contact pose above the target along its normal
    yaw_tolerance: 0.05              # [rad] free yaw about the normal when the exact yaw is out of reach
    goal_count: 6                    # IK goals given to RRTConnect (ob.GoalStates)
    attempts: 8                      # RRTConnect attempts (each retry: more goals, more time)
    attempt_time: 0.4                # [s] per attempt
    max_planning_time: 5.0           # [s] bound of one plan (goal searches + attempts), on ik_clock
    padding: 0.005                   # [m] robot shapes inflated while planning
    max_acceleration: 1.0            # [rad/s^2]
    velocity_scale: 1.0              # fraction of the URDF velocity limit (0.5 rad/s)
    # --- scene (standing sole frame)
    standing_surface_size: [0.3, 0.4, 0.02]   # [m] lx, ly, thickness of the plate under the standing foot
    target_surface_size: [0.4, 0.4, 0.02]     # [m] plate under the target foot pose
    # obstacles: [cx, cy, cz, qx, qy, qz, qw, lx, ly, lz, ...]   # [m] boxes, 10 numbers each (unset: none)
    # --- execution
    magnet_timeout_s: 10.0           # [s] one set_magnet_mode call
    arm_timeout_margin_s: 5.0        # [s] beyond a trajectory's duration
    arm_goal_tolerance: 0.02         # [rad] joint_states this close to the end = done
    joint_states_timeout_s: 3.0      # [s] joint_states older than this = unknown joints (waited for once)
