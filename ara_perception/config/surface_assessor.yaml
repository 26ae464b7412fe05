# surface_assessor: the switching control's eye. Lab defaults (aralab-unr/HybridRobot
# pcl_server.launch and the paper's experiment); groups may also be written as dotted keys.
surface_assessor:
  ros__parameters:
    camera_to_base:                 # fixed extrinsic, p_base = R p_cam + t
      translation: [0.10, 0.0, 0.50]                          # [m] camera origin in base_link
      rotation: [0.6830127, -0.6830127, 0.1830127, -0.1830127]  # [qx,qy,qz,qw] optical frame pitched 60 deg down
    # --- stage 1: pre-processing (camera optical frame)
    passthrough:
      min: [-1.0, -1.0, 0.5]        # [m] box lower corner (lab: depth z in [0.5, 0.72])
      max: [1.0, 1.0, 0.72]         # [m] box upper corner
    voxel_size: 0.0                 # [m] voxel leaf (lab: 5 mm; 0 = none: the foothold raster is the grid)
    # --- stage 2: planes (S_pa)
    ransac:
      distance_threshold: 0.01      # [m] (lab: 0.01)
      iterations: 100               # [-] (lab: 100)
      seed: 42                      # [-] RNG seed: reproducible planes
      sample_points: 4096           # [-] RANSAC on this many points, inliers at full resolution (0 = Open3D on all)
    plane:
      max_planes: 4                 # [-] planes extracted in turn
      min_remaining_ratio: 0.3      # [-] go on while > 30 % of the points remain (lab rule)
      min_inliers: 100              # [-] smaller planes are ignored (after voxel)
    # --- stage 3: area (S_am)
    boundary:
      slice_width: 0.02             # [m] alpha_s of Algorithm 1 (lab: 0.02)
    foot:
      length: 0.24                  # [m] along the foot pose x axis (lab launch: 0.24)
      width: 0.28                   # [m] (lab launch: 0.28)
    area:
      method: footprint             # footprint (safe, default) | paper (Algorithm 2)
      candidates: 5                 # [-] n (paper)
      neighbors: 3                  # [-] m (paper)
      tolerance: 0.02               # [-] t, relative (paper's experiment: 0.02)
    foothold:
      cell_size: 0.005              # [m] occupancy raster cell
      yaw_step_deg: 15.0            # [deg] yaw search step over [0, 180)
      min_clearance: 0.0            # [m] conservative clearance required to the edge
      fill_cells: 2                 # [cells] empty specks this small are dropouts, filled
      max_gap: 0.02                 # [m] unmeasured gaps narrower than this (seen on both sides) are bridged
    # --- stage 4: height (S_hc)
    height:
      base_height: 0.0              # [m] standing surface z in base_link
      tolerance: 0.02               # [m] |z - base_height| allowed (paper: 7 cm step must fail)
      max_tilt_deg: 10.0            # [deg] plane normal vs base z (a wall is not drivable)
    # --- stage 5: reach (the arm's reach table of ara_inchworm; inch-worm mode only)
    reach:
      method: table                 # table: a foothold the arm reaches (ara_inchworm's reach table) | none: most clearance
      table: ''                     # reach table .npz ('' = the one installed with ara_inchworm)
      margin: 0.005                 # [m] kept from the border of the reachable region
      yaw_tolerance: 0.05           # [rad] the jump planner's free yaw (inchworm_planner yaw_tolerance)
      foot_separation: 0.22         # [m] feet distance in the mobile configuration (inchworm_planner)
      wheel_contact_x: 0.17         # [m] front wheel contacts ahead of base_link
      wheel_contact_y: 0.10         # [m] wheel contacts either side of base_link (the edge is measured there)
      edge_margin: 0.01             # [m] an approach stops the front wheels this short of the standing edge
      approach_step: 0.005          # [m] resolution of approach_distance
      candidate_step: 0.005         # [m] spacing of the foot centres tried
