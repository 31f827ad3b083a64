# Inline four-cylinder engine on the focalized, TRA-decoupled mounts of config/
# focalized_decoupled.yaml (Park & Singh, section 3.4, Table 4): the example of engine-order
# run-ups (mount-analysis runup, docs/static_and_runup.md). The crank geometry is that of a
# typical 1.6 litre petrol four (81.5 mm stroke, 134 mm rods, 0.45 kg reciprocating mass per
# cylinder, 88 mm bore pitch, flat crank 0-180-180-0 deg): its first-order forces and couples
# balance, the second-order vertical shaking force 4 m r lambda w^2 remains. The crank-torque
# map (inline4_torque_map.csv, orders 2 and 4: the firing order and its harmonic) is
# illustrative, not measured.
/**:
  ros__parameters:
    body:
      mass: 50.5                                 # kg
      inertia: [1.65, 2.43, 2.54, 0.0, 0.0, 0.0]  # kg m^2: Ixx, Iyy, Izz, Ixy, Ixz, Iyz
    excitation:
      torque_axis: [1.0, 0.0, 0.0]               # crankshaft axis
      orders: [2.0, 4.0]                         # firing order of a four-stroke four, 2nd harmonic
      torque_map: inline4_torque_map.csv         # relative to this file
    engine:
      cylinders: 4
      layout: inline
      crank_angles_deg: [0.0, 180.0, 180.0, 0.0]  # flat crank
      reciprocating_mass: 0.45                   # kg per cylinder
      stroke: 0.0815                             # m
      rod_length: 0.134                          # m
      cylinder_spacing: 0.088                    # m
      crank_center: [0.0, 0.0, -0.06]            # m: crank axis 60 mm below the CG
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
