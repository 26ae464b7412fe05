# The surface assessment of one point cloud (ara_perception/surface_assessor).
# The paper's switching value S = S_pa * S_am * S_hc and the mode it implies.
# Poses, normals and centroids are in the frame named by header.frame_id (base_link).

uint8 MOBILE=0     # S is true: keep driving
uint8 INCHWORM=1   # a plane with room for a foot exists but it is not drivable: worm onto it
uint8 HOLD=2       # no usable plane: stop the wheels, hold both magnets

std_msgs/Header header          # stamp = the cloud's capture time

bool plane_available            # S_pa: RANSAC found a target plane
bool area_available             # S_am: a foot rectangle fits wholly on the plane
bool height_available           # S_hc: the plane is the standing surface (height and tilt)
bool switch_value               # S = S_pa and S_am and S_hc
uint8 mode                      # MOBILE, INCHWORM or HOLD

bool foot_pose_valid            # false when no foothold was found (foot_pose is then identity)
geometry_msgs/Pose foot_pose    # centre of the foot rectangle on the surface; z = surface normal, x along foot.length
float64 foot_clearance          # [m] smallest distance from the foot rectangle to the surface edge
float64 approach_distance       # [m] straight drive along base +x after which the arm reaches foot_pose: 0 = reachable now, NaN = no reachable foothold even after an approach within the standing surface
float64 standing_edge_distance  # [m] along base +x from base_link to the measured edge of the standing surface (NaN when not measured)
geometry_msgs/Vector3 plane_normal    # unit normal, pointing away from the steel (towards the sensor)
geometry_msgs/Point plane_centroid    # [m]
float64 height_difference       # [m] target plane height minus the standing surface height (NaN when unknown)
float64 tilt_deg                # [deg] angle between the plane normal and base z (NaN when unknown)
uint32 inlier_count             # RANSAC inliers of the target plane
uint32 plane_count              # planes extracted from the cloud
uint32 input_points             # points received
uint32 dropped_points           # NaN / inf points dropped
float64 processing_time_ms      # [ms] total time of the assessment
string reason                   # why this mode (human readable)
