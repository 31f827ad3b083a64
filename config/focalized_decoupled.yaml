# Focalized engine of Park & Singh, section 3.4, non-proportional TRA design of Table 4:
# springs at the C_p row positions (as config/focalized.yaml), the damping elements of mounts 1, 2
# (high damping, c_a = 3000 N s/m, L_c = 25) at the C_N row positions (318, -101, -150) and
# (318, 101, -150) mm;
# mounts 3, 4 low-damped (c_a = 300, L_c = 2.5) with their dampers at the spring positions.
# Both K and C satisfy the TRA eigenproblems (Eq. 30a,b): decoupled. The exact damper height
# for 101 mm is 0.101*24*sin30*cos30/(25 sin^2 30 + cos^2 30) = 0.14995 m; Table 4 rounds to 150 mm.
/**:
  ros__parameters:
    body:
      mass: 50.5                                 # kg
      inertia: [1.65, 2.43, 2.54, 0.0, 0.0, 0.0]  # kg m^2: Ixx, Iyy, Izz, Ixy, Ixz, Iyz
    excitation:
      torque_axis: [1.0, 0.0, 0.0]               # crankshaft axis
    damping:
      model: mount
      rayleigh: [0.0, 0.0]
    tra:
      tolerance: 0.01
    analysis:
      band_hz: [1.0, 80.0]                # covers the six modes (25-56 Hz)
    frame_id: powertrain
    mount_names: [m1, m2, m3, m4]
    mounts:
      m1:
        position: [0.318, -0.198, -0.094]        # m
        orientation_deg: [30.0, 0.0, 0.0]        # compression axis tilted towards +y
        stiffness: [840000.0, 336000.0, 336000.0]  # N/m: k_a, k_b, k_c
        damping: [3000.0, 120.0, 120.0]          # N s/m: c_a, c_b, c_c (high)
        damper_position: [0.318, -0.101, -0.150]  # m, Table 4 row C_N
      m2:
        position: [0.318, 0.198, -0.094]
        orientation_deg: [-30.0, 0.0, 0.0]       # compression axis tilted towards -y
        stiffness: [840000.0, 336000.0, 336000.0]
        damping: [3000.0, 120.0, 120.0]
        damper_position: [0.318, 0.101, -0.150]
      m3:
        position: [-0.318, -0.198, -0.094]
        orientation_deg: [30.0, 0.0, 0.0]
        stiffness: [840000.0, 336000.0, 336000.0]
        damping: [300.0, 120.0, 120.0]
      m4:
        position: [-0.318, 0.198, -0.094]
        orientation_deg: [-30.0, 0.0, 0.0]
        stiffness: [840000.0, 336000.0, 336000.0]
        damping: [300.0, 120.0, 120.0]
