# One corrosion defect on the structure, merged over every view of it (ara_inspection).
uint32 id
string surface_id                       # the surface it lies on
geometry_msgs/Vector3 surface_normal    # unit normal of that surface (map frame)
geometry_msgs/Point[] outline           # [m] polygon in the map frame, on the surface plane (not closed: last != first)
geometry_msgs/Point centroid            # [m] map frame
float64 area_cm2                        # [cm2]
builtin_interfaces/Time first_seen
builtin_interfaces/Time last_seen
uint32 views                            # frames that saw it
float32 mean_probability                # mean network probability over its pixels and views
