# V6 diesel, Table 5 C_p design (as v6_decoupled.yaml) with mounts 1 and 2 highly damped at the
# spring positions: non-proportional damping of sigma = 1.0 in the paper's normalisation
# (sigma of Eq. 31 over that of v6_decoupled with mount 1's damping x10). The paper's Fig. 10,
# dashed curves (Park & Singh, J. Sound Vib. 313(3-5):841-857, 2008).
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
        damping: [1551.58, 620.63, 620.63]       # N s/m: highly damped
      m2:
        position: [0.25, 0.324, -0.141]                # m, Table 5 C_p
        orientation_deg: [-55.0, 0.0, 0.0]
        stiffness: [250000.0, 100000.0, 100000.0]        # N/m: k_a 250 N/mm, L_k 2.5, k_c = k_b
        damping: [1551.58, 620.63, 620.63]       # N s/m: highly damped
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
