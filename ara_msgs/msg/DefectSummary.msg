# Corrosion found in one camera image (ara_inspection/inspector).
std_msgs/Header header                  # stamp = the image's capture time
float32 defect_fraction                 # corroded pixels / all pixels
ara_msgs/DefectRegion[] regions
bool robot_pose_valid                   # false when no odometry was available at capture time
geometry_msgs/PoseStamped robot_pose    # the robot pose at capture time (odom frame)
float32 inference_ms                    # [ms] pre-processing + network + post-processing
