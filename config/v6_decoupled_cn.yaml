# V6 diesel of Park & Singh (J. Sound Vib. 313(3-5):841-857, 2008), Table 5, row C_N: the
# springs at the C_p positions (as v6_decoupled.yaml), the damping elements of all four mounts
# at the C_N positions, mounts 1 and 2 highly damped so that sigma = 1.1 in the paper's
# normalisation (sigma of Eq. 31 over that of v6_decoupled with mount 1's damping x10), as the
# paper states. The damping values are not printed; see docs/paper_data.md sections 5, 7.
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
        damping: [1438.03, 575.214, 575.214]       # N s/m: highly damped
        damper_position: [0.25, -0.181, -0.117]  # m, Table 5 C_N
      m2:
        position: [0.25, 0.324, -0.141]                # m, Table 5 C_p
        orientation_deg: [-55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [1438.03, 575.214, 575.214]       # N s/m: highly damped
        damper_position: [0.25, 0.18, -0.119]  # m, Table 5 C_N
      m3:
        position: [-0.25, -0.286, -0.143]                # m, Table 5 C_p
        orientation_deg: [55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [194.5, 77.8, 77.8]       # N s/m: 0.778 ms * k
        damper_position: [-0.25, -0.2, -0.091]  # m, Table 5 C_N
      m4:
        position: [-0.25, 0.34, -0.118]                # m, Table 5 C_p
        orientation_deg: [-55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [194.5, 77.8, 77.8]       # N s/m: 0.778 ms * k
        damper_position: [-0.25, 0.215, -0.07]  # m, Table 5 C_N
