# Focalized engine of Park & Singh, section 3.4, with the paper's two high-damped (hydraulic-like)
# mounts 1 and 2 on one side: c_a = 3000 N s/m, L_c = c_a/c_b = 25 (c_b = c_c = 120 N s/m);
# mounts 3 and 4 stay low-damped (c_a = 300, L_c = 2.5). Body, stiffness, orientation and positions
# as config/focalized.yaml (Table 4, row C_p). The stiffness is still TRA-decoupled, but the
# damping matrix is non-proportional and couples the roll mode: not decoupled.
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
      m2:
        position: [0.318, 0.198, -0.094]
        orientation_deg: [-30.0, 0.0, 0.0]       # compression axis tilted towards -y
        stiffness: [840000.0, 336000.0, 336000.0]
        damping: [3000.0, 120.0, 120.0]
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
