# A deck slab and, across a gap, the top flange of an I-beam running across the robot's path
# (5 cm lower, 0.36 m wide, bolt holes along both edges), its web and bottom flange below.
# The robot starts on the deck; the flange is not reachable on wheels (gap and height), and a foothold
# on it (between the bolt rows) lies beyond the arm's reach across the gap (below), so the mission's
# correct end is HOLD at the deck's edge with both feet held.
name: ibeam
description: deck slab, 0.10 m gap, I-beam top flange 0.05 m lower (bolted), web, bottom flange
texel_size: 0.001          # [m]
seed: 11
surfaces:
  - name: deck
    normal: [0, 0, 1]
    vertices: [[-0.45, -0.50, 0.0], [0.85, -0.50, 0.0], [0.85, 0.50, 0.0], [-0.45, 0.50, 0.0]]
    rust:
      - circle: {center: [0.40, 0.20, 0.0], radius: 0.04}
      - polygon: [[0.62, -0.12, 0.0], [0.74, -0.16, 0.0], [0.78, -0.05, 0.0], [0.66, -0.02, 0.0]]
  - name: flange_top
    normal: [0, 0, 1]
    vertices: [[0.95, -0.80, -0.05], [1.31, -0.80, -0.05], [1.31, 0.80, -0.05], [0.95, 0.80, -0.05]]
    holes:
      - circle: {center: [0.975, -0.45, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [0.975, -0.15, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [0.975, 0.15, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [0.975, 0.45, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [1.285, -0.45, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [1.285, -0.15, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [1.285, 0.15, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [1.285, 0.45, -0.05], radius: 0.011, segments: 20}
    rust:
      - polygon: [[1.02, -0.30, -0.05], [1.20, -0.34, -0.05], [1.24, -0.22, -0.05], [1.06, -0.18, -0.05]]
      - circle: {center: [1.15, 0.30, -0.05], radius: 0.05}
  - name: flange_edge          # the flange's front edge face (15 mm thick plate)
    normal: [-1, 0, 0]
    vertices: [[0.95, -0.80, -0.065], [0.95, 0.80, -0.065], [0.95, 0.80, -0.05], [0.95, -0.80, -0.05]]
  - name: web_front
    normal: [-1, 0, 0]
    vertices: [[1.124, -0.80, -0.435], [1.124, 0.80, -0.435], [1.124, 0.80, -0.065], [1.124, -0.80, -0.065]]
    rust:
      - circle: {center: [1.124, 0.0, -0.30], radius: 0.06}
  - name: flange_bottom
    normal: [0, 0, 1]
    vertices: [[0.95, -0.80, -0.435], [1.124, -0.80, -0.435], [1.124, 0.80, -0.435], [0.95, 0.80, -0.435]]
markers:
  - {id: 5, surface: deck, center: [0.48, 0.15, 0.0], size: 0.08}
  - {id: 6, surface: deck, center: [0.48, -0.15, 0.0], size: 0.08}
# What this robot does here: it holds at the deck's edge (see step_down.yaml and ara_sim/README.md):
# with the 0.10 m gap a foothold on the flange needs its centre >= 0.205 + 0.10 + 0.12 = 0.425 m ahead
# of base_link, and the arm sets a foot flat at most 0.325 m ahead.
mission:
  expect: hold
  why: >-
    a foothold on the flange across the 0.10 m gap needs its centre >= 0.425 m ahead of base_link;
    the arm's flat-foot reach ends at 0.325 m
robot:
  surface: deck
  position: [0.0, 0.0, 0.0]
  heading: [1, 0, 0]
