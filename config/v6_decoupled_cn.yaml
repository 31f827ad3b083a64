# V6 diesel of Park & Singh (J. Sound Vib. 313(3-5):841-857, 2008), Table 5, row C_N: the
# springs at the C_p positions (as v6_decoupled.yaml), the damping elements of all four mounts
# at the C_N positions. The rates are not printed: docs/scripts/v6_cn_damping.py derives them
# from the C_N row (docs/paper_data.md section 5). Per pair the row is section 3.4's focal
# condition with L_c = c_a/c_b of about 22 (front) and 2.85 (rear); per mount, for a pure-roll
# TRA, L_c = 23.8, 20.4, 2.55, 3.24. The reconstructed body's TRA leans 4.4 deg off the crank
# axis, so the rates below are the smallest relative change of those that satisfies Eq. (30b)
# exactly for it (damping residual 1e-15), scaled to sigma = 1.1 in the paper's normalisation.
# The stiffness residual stays that of Table 5's C_p springs (0.15): still coupled.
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
        damping: [1560.96, 119.558, 119.558]  # N s/m: L_c 13.1 (highly damped)
        damper_position: [0.25, -0.181, -0.117]  # m, Table 5 C_N
      m2:
        position: [0.25, 0.324, -0.141]                # m, Table 5 C_p
        orientation_deg: [-55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [589.767, 247.102, 247.102]  # N s/m: L_c 2.39
        damper_position: [0.25, 0.18, -0.119]  # m, Table 5 C_N
      m3:
        position: [-0.25, -0.286, -0.143]                # m, Table 5 C_p
        orientation_deg: [55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [215.847, 7.91245, 7.91245]  # N s/m: L_c 27.3
        damper_position: [-0.25, -0.2, -0.091]  # m, Table 5 C_N
      m4:
        position: [-0.25, 0.34, -0.118]                # m, Table 5 C_p
        orientation_deg: [-55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [22.6227, 17.2161, 17.2161]  # N s/m: L_c 1.31
        damper_position: [-0.25, 0.215, -0.07]  # m, Table 5 C_N
