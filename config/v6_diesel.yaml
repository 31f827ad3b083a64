# V6 diesel engine of Park & Singh, section 3.1, Table 1 (mount stiffness, locations, angles);
# the paper takes it from its reference [8]. How the garbled Table 1 was read, and every choice
# below, is documented in docs/paper_data.md. In short:
# - Frame: the paper's analysis frame, crankshaft (torque) axis = x, z up, origin at the CG.
#   Table 1's own frame has the crank along y; it is turned +90 deg about z here:
#   (x, y, z) = (-y1, x1, z1) and psi = psi1 - 90 deg (this is Table 5's frame).
# - Mount 3's z is read as -229 mm (the text shows 229; see docs/paper_data.md).
# - Mass, inertia and mount damping are NOT in the paper (they come from its ref. [8]): they
#   were reconstructed together (docs/scripts/v6_reconstruction.py) from Table 2 (undamped
#   and damped frequencies within 0.9 %), Table 5's C_p design and Table 3's C_p modes;
#   c = beta_i * k with one beta_i per mount (non-proportional damping). The paper's tables
#   cannot all hold at once; docs/paper_data.md says what fits and what does not.
/**:
  ros__parameters:
    body:
      mass: 166.53                                       # kg (reconstructed, see above)
      inertia: [18.62, 25.889, 35.072, -1.167, 2.459, -3.232]  # kg m^2: Ixx Iyy Izz Ixy Ixz Iyz
    excitation:
      torque_axis: [1.0, 0.0, 0.0]                       # crankshaft axis
    damping:
      model: mount
      rayleigh: [0.0, 0.0]
    tra:
      tolerance: 0.01
    analysis:
      band_hz: [1.0, 30.0]
    frame_id: powertrain
    mount_names: [m1, m2, m3, m4]
    mounts:
      m1:   # Table 1 mount 1: r = (-225, -309, -199) mm, angles (0, -45, 0) deg
        position: [0.309, -0.225, -0.199]                # m
        orientation_deg: [0.0, -45.0, -90.0]             # deg, Eq. (4)
        stiffness: [170000.0, 45000.0, 45000.0]          # N/m: k_a, k_b, k_c
        damping: [1940.0, 514.0, 514.0]                  # N s/m: 0.01142 s * k
      m2:   # Table 1 mount 2: r = (361, -282, -251) mm, angles (0, -39, 180) deg
        position: [0.282, 0.361, -0.251]
        orientation_deg: [0.0, -39.0, 90.0]
        stiffness: [232000.0, 126000.0, 109000.0]
        damping: [3150.0, 1710.0, 1480.0]                # 0.01358 s * k
      m3:   # Table 1 mount 3: r = (-195, 141, 229 read as -229) mm, angles (0, -75, 0) deg
        position: [-0.141, -0.195, -0.229]
        orientation_deg: [0.0, -75.0, -90.0]
        stiffness: [224000.0, 434000.0, 49000.0]
        damping: [2600.0, 5040.0, 569.0]                 # 0.01162 s * k
      m4:   # Table 1 mount 4: r = (293, 167, -245) mm, angles (0, -45, 180) deg
        position: [-0.167, 0.293, -0.245]
        orientation_deg: [0.0, -45.0, 90.0]
        stiffness: [217000.0, 464000.0, 116000.0]
        damping: [2720.0, 5810.0, 1450.0]                # 0.01253 s * k
