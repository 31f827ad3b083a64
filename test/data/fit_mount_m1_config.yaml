# mount m1 fitted by fit-mount to docs/hydraulic_mount_m1.csv: k_a = 369150 N/m, c_a = 163 N s/m, rms error 8.95e-09 %
mount_analysis:
  ros__parameters:
    body:
      mass: 50.5
      inertia: [1.65, 2.43, 2.54, 0.0, 0.0, 0.0]
    excitation:
      torque_axis: [1.0, 0.0, 0.0]
      orders: []
      torque_amplitude: [1.0]
      torque_map: ''
    damping:
      model: mount
      rayleigh: [0.0, 0.0]
    tra: {tolerance: 0.01}
    analysis:
      band_hz: [1.0, 80.0]
      points: 400
      allow_rigid_body_modes: false
      evaluation_hz: 25.0
    frame_id: powertrain
    record: {path: '', directory: ~/.ros/mount_analysis}
    torque_qos: reliable
    stream: {time_jump_reset_s: 1.0, depth: 1000}
    publish: {decimation: 1, mount_forces: true, local_forces: false, reliability: reliable}
    decouple:
      variables: []
      apply: false
    visualization:
      fixed_frame: chassis
      rate_hz: 30.0
      scale: 50.0
      body_size: []
      mode: 0
      time_scale: 10.0
    static:
      gravity: [0.0, 0.0, -9.81]
      torques: [200.0, -60.0]
    engine:
      cylinders: 0
      layout: inline
      bank_angle_deg: 90.0
      crank_angles_deg: []
      reciprocating_mass: 0.0
      stroke: 0.09
      rod_length: 0.15
      cylinder_spacing: 0.09
      crank_center: [0.0, 0.0, 0.0]
    mount_names: [m1, m2, m3, m4]
    mounts:
      m1:
        decoupler_gap_m: 0.0005
        position: [0.318, -0.198, -0.094]
        orientation_deg: [30.0, 0.0, 0.0]
        stiffness: [369149.999996288, 336000.0, 336000.0]
        damping: [162.9999999834949, 120.0, 120.0]
        damper_position: []
        damper_orientation_deg: []
        track: [400000.0000037121, 4000.000000010159, 99.99999999830425]
        maxwell_stiffness: []
        maxwell_damping: []
      m2:
        decoupler_gap_m: 0.0005
        position: [0.318, 0.198, -0.094]
        orientation_deg: [-30.0, 0.0, 0.0]
        stiffness: [369150.0, 336000.0, 336000.0]
        damping: [163.0, 120.0, 120.0]
        damper_position: []
        damper_orientation_deg: []
        track: [400000.0, 4000.0, 100.0]
      m3:
        position: [-0.318, -0.198, -0.094]
        orientation_deg: [30.0, 0.0, 0.0]
        stiffness: [840000.0, 336000.0, 336000.0]
        damping: [300.0, 120.0, 120.0]
        damper_position: []
        damper_orientation_deg: []
      m4:
        position: [-0.318, 0.198, -0.094]
        orientation_deg: [-30.0, 0.0, 0.0]
        stiffness: [840000.0, 336000.0, 336000.0]
        damping: [300.0, 120.0, 120.0]
        damper_position: []
        damper_orientation_deg: []
