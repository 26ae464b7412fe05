# The corrosion map of the structure (ara_inspection), latched; every defect merged over all views.
std_msgs/Header header                  # frame_id = the map frame the outlines are in
ara_msgs/Defect[] defects
float64 inspected_area_m2               # [m2] steel surface seen by registered frames
uint32 frames_used                      # frames registered on the steel and merged
uint32 frames_refused                   # frames that could not be registered (no depth, no pose, off the steel)
