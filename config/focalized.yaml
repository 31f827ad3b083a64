# Focalized engine of Park & Singh, section 3.4
# (J. Sound Vib. 313(3-5):841-857, 2008):
# m = 50.5 kg, Ixx 1.65, Iyy 2.43, Izz 2.54 kg m^2, no products of inertia; k_a = 8.4e5 N/m,
# L_k = k_a/k_b = 2.5 (k_c = k_b assumed), mounts inclined 30 deg towards the crank (x) axis;
# positions from Table 4, row C_p (proportional-damping TRA design, mm -> m).
# Four low-damped mounts: c_a = 300 N s/m, L_c = c_a/c_b = 2.5 (c_c = c_b).
# Stiffness and damping are both proportional to the same mount pattern, so the TRA decoupling
# of K alone is enough. The focalization height for these numbers is 0.0935 m; Table 4 rounds it
# to 94 mm (stiffness residual 1.6e-3). See docs/paper_data.md.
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
        damping: [300.0, 120.0, 120.0]           # N s/m: c_a, c_b, c_c
      m2:
        position: [0.318, 0.198, -0.094]
        orientation_deg: [-30.0, 0.0, 0.0]       # compression axis tilted towards -y
        stiffness: [840000.0, 336000.0, 336000.0]
        damping: [300.0, 120.0, 120.0]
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
