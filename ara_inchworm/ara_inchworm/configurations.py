"""Named arm configurations (joint positions [rad], the URDF's joint order, standing foot = base).

Both were found with this package's IK on the URDF model (and are checked against it in the tests):
- MOBILE: the mobile transformation, the moving foot lying flat on the standing plane 0.22 m behind
  (-x) the standing foot, soles coplanar, 3 cm between the feet (the arm reaches towards -x);
- P_CONV: the paper's convenient pose, the moving foot lifted 0.15 m straight up from the floor at
  x = -0.25 m and kept level; reached from MOBILE by lifting off along the normal and a joint-space line.
"""

MOBILE = (-0.5946, 0.0, -1.0744, -0.4804, 0.0, -0.2064)
P_CONV = (-0.4059, 0.0, -0.6074, -0.5036, 0.0, -0.8389)

#: Where the moving foot's sole lies in MOBILE (the standing sole frame): x [m]
MOBILE_FOOT_X = -0.22
P_CONV_FOOT = (-0.25, 0.0, 0.15)
