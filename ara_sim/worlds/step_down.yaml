# The paper's height check (Fig. checkHeight): a second slab 7 cm below the standing one.
# The robot starts on the upper slab and drives to the step: the lower plane is 7 cm below the base
# (S_hc false), so it cannot drive on; a jump down would need a foothold the arm cannot reach (below),
# so the mission's correct end is HOLD at the step with both feet held.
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
# What this robot does here: it holds at the step (measured, see ara_sim/README.md "step_down and
# ibeam"). It drives to where perception sees a foothold on the lower slab, finds it out of the arm's
# reach even after an approach, approaches the measured edge (front wheels 1 cm short) to look from
# nearer, and holds with the reach model's reason: the upper slab's edge and the bottom of the view
# hide at least 2.5 cm of the lower slab past the riser, so the 0.24 m-long foot rectangle's centre
# lies >= 0.325 m ahead of base_link, where the arm's flat-foot reach 7 cm lower ends (0.43 m ahead of
# the standing rear foot).
mission:
  expect: hold
  why: >-
    a foothold wholly on the measured lower slab needs its centre >= 0.325 m ahead of base_link with the
    front wheels at the edge; the arm's flat-foot reach 7 cm lower ends there (0.32 m)
robot:
  surface: upper
  position: [0.0, 0.0, 0.0]
  heading: [1, 0, 0]
