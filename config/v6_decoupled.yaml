# V6 diesel of Park & Singh (J. Sound Vib. 313(3-5):841-857, 2008), Table 5, row C_p: the
# paper's TRA design for proportional damping. k_a = 250 N/mm, L_k = k_a/k_b = 2.5, k_c = k_b
# (not printed), every mount inclined 55 deg towards the crank axis (theta = +55 at y < 0, -55
# at y > 0). Damping proportional: c = 0.778 ms * k (fitted to Table 3's 2.1 % roll and 2.5 %
# bounce damping ratios). Body: the V6 reconstructed in docs/paper_data.md (as v6_diesel.yaml).
# As printed, Table 5 is NOT exactly decoupled for this body (stiffness residual 0.15, see
# docs/paper_data.md sections 5, 7): the paper's decoupled V6 cannot be reproduced from its tables.
/**:
  ros__parameters:
    body:
      mass: 166.53                                 # kg (reconstructed)
      inertia: [18.62, 25.889, 35.072, -1.167, 2.459, -3.232]  # kg m^2: Ixx Iyy Izz Ixy Ixz Iyz
    excitation:
      torque_axis: [1.0, 0.0, 0.0]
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
      m1:
        position: [0.25, -0.348, -0.055]                # m, Table 5 C_p
        orientation_deg: [55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [194.5, 77.8, 77.8]       # N s/m: 0.778 ms * k
      m2:
        position: [0.25, 0.324, -0.141]                # m, Table 5 C_p
        orientation_deg: [-55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [194.5, 77.8, 77.8]       # N s/m: 0.778 ms * k
      m3:
        position: [-0.25, -0.286, -0.143]                # m, Table 5 C_p
        orientation_deg: [55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [194.5, 77.8, 77.8]       # N s/m: 0.778 ms * k
      m4:
        position: [-0.25, 0.34, -0.118]                # m, Table 5 C_p
        orientation_deg: [-55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [194.5, 77.8, 77.8]       # N s/m: 0.778 ms * k
