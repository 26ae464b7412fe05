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
    vertices: [[-0.45, -0.50, 0.0], [0.55, -0.50, 0.0], [0.55, 0.50, 0.0], [-0.45, 0.50, 0.0]]
    rust:
      - circle: {center: [0.25, 0.20, 0.0], radius: 0.04}
  - name: flange_top
    normal: [0, 0, 1]
    vertices: [[0.65, -0.80, -0.05], [1.01, -0.80, -0.05], [1.01, 0.80, -0.05], [0.65, 0.80, -0.05]]
    holes:
      - circle: {center: [0.675, -0.45, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [0.675, -0.15, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [0.675, 0.15, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [0.675, 0.45, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [0.985, -0.45, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [0.985, -0.15, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [0.985, 0.15, -0.05], radius: 0.011, segments: 20}
      - circle: {center: [0.985, 0.45, -0.05], radius: 0.011, segments: 20}
    rust:
      - polygon: [[0.72, -0.30, -0.05], [0.90, -0.34, -0.05], [0.94, -0.22, -0.05], [0.76, -0.18, -0.05]]
      - circle: {center: [0.85, 0.30, -0.05], radius: 0.05}
  - name: flange_edge          # the flange's front edge face (15 mm thick plate)
    normal: [-1, 0, 0]
    vertices: [[0.65, -0.80, -0.065], [0.65, 0.80, -0.065], [0.65, 0.80, -0.05], [0.65, -0.80, -0.05]]
  - name: web_front
    normal: [-1, 0, 0]
    vertices: [[0.824, -0.80, -0.435], [0.824, 0.80, -0.435], [0.824, 0.80, -0.065], [0.824, -0.80, -0.065]]
    rust:
      - circle: {center: [0.824, 0.0, -0.30], radius: 0.06}
  - name: flange_bottom
    normal: [0, 0, 1]
    vertices: [[0.65, -0.80, -0.435], [0.824, -0.80, -0.435], [0.824, 0.80, -0.435], [0.65, 0.80, -0.435]]
markers:
  - {id: 5, surface: deck, center: [0.48, 0.15, 0.0], size: 0.08}
  - {id: 6, surface: deck, center: [0.48, -0.15, 0.0], size: 0.08}
robot:
  surface: deck
  position: [0.0, 0.0, 0.0]
  heading: [1, 0, 0]
