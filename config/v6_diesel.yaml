# V6 diesel engine of Park & Singh, section 3.1, Table 1 (mount stiffness, locations, angles);
# the paper takes it from its reference [8]. How the garbled Table 1 was read, and every choice
# below, is documented in docs/paper_data.md. In short:
# - Frame: the paper's analysis frame, crankshaft (torque) axis = x, z up, origin at the CG.
#   Table 1's own frame has the crank along y; it is turned +90 deg about z here:
#   (x, y, z) = (-y1, x1, z1) and psi = psi1 - 90 deg (this is Table 5's frame).
# - Mount 3's z is read as -229 mm (the text shows 229; see docs/paper_data.md).
# - Mass and inertia are NOT in the paper (they come from its ref. [8]): they were fitted
#   (scipy least_squares; 150-250 kg, principal moments 3-35 kg m^2, |products| <= 6 kg m^2,
#   triangle inequalities) to Table 2's nominal undamped frequencies 4.47, 5.97, 7.48, 9.87,
#   12.27, 16.45 Hz, which they reproduce to 0.01 %.
# - Mount damping is NOT in the paper either: c = beta_i * k per mount (beta_i in s, one per
#   mount, fitted to Table 2's complex-mode damping ratios 16, 23, 30, 41, 47, 65 % and damped
#   frequencies 4.43 ... 12.49 Hz). The betas differ between mounts: non-proportional damping.
/**:
  ros__parameters:
    body:
      mass: 167.2                                        # kg (fitted, see above)
      inertia: [19.26, 26.53, 33.0, -2.43, 2.78, -3.06]  # kg m^2: Ixx Iyy Izz Ixy Ixz Iyz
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
        damping: [1940.0, 513.0, 513.0]                  # N s/m: 0.0114 s * k
      m2:   # Table 1 mount 2: r = (361, -282, -251) mm, angles (0, -39, 180) deg
        position: [0.282, 0.361, -0.251]
        orientation_deg: [0.0, -39.0, 90.0]
        stiffness: [232000.0, 126000.0, 109000.0]
        damping: [3130.0, 1700.0, 1470.0]                # 0.0135 s * k
      m3:   # Table 1 mount 3: r = (-195, 141, 229 read as -229) mm, angles (0, -75, 0) deg
        position: [-0.141, -0.195, -0.229]
        orientation_deg: [0.0, -75.0, -90.0]
        stiffness: [224000.0, 434000.0, 49000.0]
        damping: [2600.0, 5030.0, 568.0]                 # 0.0116 s * k
      m4:   # Table 1 mount 4: r = (293, 167, -245) mm, angles (0, -45, 180) deg
        position: [-0.167, 0.293, -0.245]
        orientation_deg: [0.0, -45.0, 90.0]
        stiffness: [217000.0, 464000.0, 116000.0]
        damping: [2730.0, 5850.0, 1460.0]                # 0.0126 s * k
