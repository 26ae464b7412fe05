# A deck slab and, across a gap, the top flange of an I-beam running across the robot's path
# (5 cm lower, 0.36 m wide, bolt holes along both edges), its web and bottom flange below.
# The robot starts on the deck; the flange is not reachable on wheels (gap and height), so it
# must find a foothold on the narrow flange between the bolt rows and inch-worm onto it.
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
robot:
  surface: deck
  position: [0.0, 0.0, 0.0]
  heading: [1, 0, 0]
