# --sim only (the mission demo). Perception picks the foothold rectangle by its clearance, with any
# sideways offset; on this chain a sideways offset of the foot needs a yaw about the surface
# normal (~0.1 m per rad, see ara_inchworm/README.md), so with the package's 0.05 rad a wall
# foothold 2 cm off the robot's centre line had no IK solution. 0.3 rad lets the arm turn the
# foot by up to 17 deg about its centre (corners move <= 5.5 cm: perception's reported clearance
# should cover that; see ara_sim/README.md, "The mission demo"). A 2 cm pre-contact offset keeps
# the straight approach clear of the wall's foot of the corner.
inchworm_planner:
  ros__parameters:
    yaw_tolerance: 0.3               # [rad] free yaw about the target normal
    precontact_offset: 0.02          # [m] pre-contact pose above the target along its normal
