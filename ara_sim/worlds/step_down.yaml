# The paper's height check (Fig. checkHeight): a second slab 7 cm below the standing one.
# The robot starts on the upper slab; the perception finds a plane with room for a foot but
# 7 cm lower than the base (S_hc false), so the robot inch-worms down the step.
name: step_down
description: upper slab, a 7 cm step down at x = 0.90 m, lower slab with a drain hole
texel_size: 0.001          # [m]
seed: 3
surfaces:
  - name: upper
    normal: [0, 0, 1]
    vertices: [[-0.45, -0.45, 0.0], [0.90, -0.45, 0.0], [0.90, 0.45, 0.0], [-0.45, 0.45, 0.0]]
    rust:
      - circle: {center: [0.45, -0.20, 0.0], radius: 0.05}
      - polygon: [[0.70, 0.05, 0.0], [0.80, 0.02, 0.0], [0.82, 0.12, 0.0], [0.72, 0.14, 0.0]]
  - name: riser                 # the step's vertical face
    normal: [1, 0, 0]
    vertices: [[0.90, -0.45, -0.07], [0.90, 0.45, -0.07], [0.90, 0.45, 0.0], [0.90, -0.45, 0.0]]
  - name: lower
    normal: [0, 0, 1]
    vertices: [[0.90, -0.45, -0.07], [2.10, -0.45, -0.07], [2.10, 0.45, -0.07], [0.90, 0.45, -0.07]]
    holes:
      - circle: {center: [1.60, 0.22, -0.07], radius: 0.04}   # drain hole
    rust:
      - polygon: [[1.10, 0.05, -0.07], [1.30, -0.02, -0.07], [1.35, 0.15, -0.07], [1.15, 0.22, -0.07]]
      - circle: {center: [1.50, -0.25, -0.07], radius: 0.07}
markers:
  - {id: 3, surface: upper, center: [0.50, 0.15, 0.0], size: 0.08}
  - {id: 4, surface: lower, center: [1.20, -0.30, -0.07], size: 0.08}
robot:
  surface: upper
  position: [0.0, 0.0, 0.0]
  heading: [1, 0, 0]
