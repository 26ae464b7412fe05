# The paper's experiment: two steel slabs perpendicular to each other (an inner corner).
# The robot starts on the horizontal slab facing the vertical one; it drives and inspects, finds
# the wall is not drivable (tilt 90 deg) but has room for a foot, and inch-worms onto it.
# Units: metres; colours RGB 0-255. World frame: z up, x from the start towards the wall.
name: two_slabs
description: horizontal slab, vertical slab rising at x = 1.30 m (heavily corroded, as in the paper)
texel_size: 0.001          # [m] resolution of the painted surfaces
seed: 7                    # paint pattern
background: [36, 40, 46]   # what a ray that hits nothing sees
surfaces:
  - name: floor
    normal: [0, 0, 1]
    vertices: [[-0.45, -0.45, 0.0], [1.30, -0.45, 0.0], [1.30, 0.45, 0.0], [-0.45, 0.45, 0.0]]
    colour: [176, 150, 60]
    rust:
      - polygon: [[0.70, -0.10, 0.0], [0.86, -0.14, 0.0], [0.92, -0.02, 0.0], [0.78, 0.05, 0.0]]
      - circle: {center: [0.35, 0.18, 0.0], radius: 0.045}
      - circle: {center: [0.95, 0.22, 0.0], radius: 0.06}
  - name: wall
    normal: [-1, 0, 0]
    vertices: [[1.30, -0.45, 0.0], [1.30, 0.45, 0.0], [1.30, 0.45, 0.90], [1.30, -0.45, 0.90]]
    colour: [176, 150, 60]
    holes:
      - circle: {center: [1.30, -0.30, 0.75], radius: 0.012, segments: 24}   # bolt holes
      - circle: {center: [1.30, 0.30, 0.75], radius: 0.012, segments: 24}
      - [[1.30, -0.08, 0.60], [1.30, 0.08, 0.60], [1.30, 0.08, 0.70], [1.30, -0.08, 0.70]]   # access cut-out
    rust:
      - polygon: [[1.30, -0.20, 0.10], [1.30, 0.05, 0.12], [1.30, 0.10, 0.30], [1.30, -0.15, 0.26]]
      - circle: {center: [1.30, 0.25, 0.40], radius: 0.05}
markers:
  # On the floor beside the path, in view of the camera from the start (localisation).
  - {id: 0, dictionary: DICT_4X4_50, surface: floor, center: [0.58, 0.15, 0.0], size: 0.08, x_axis: [1, 0, 0]}
  - {id: 1, dictionary: DICT_4X4_50, surface: floor, center: [0.58, -0.15, 0.0], size: 0.08, x_axis: [1, 0, 0]}
  - {id: 2, dictionary: DICT_4X4_50, surface: wall, center: [1.30, 0.0, 0.45], size: 0.08, x_axis: [0, 1, 0]}
robot:
  surface: floor
  position: [0.0, 0.0, 0.0]   # base_link origin: on the surface, between the feet
  heading: [1, 0, 0]          # base x
