# Focalized engine of Park & Singh (J. Sound Vib. 313(3-5):841-857, 2008), section 3.4, with
# mounts 1 and 2 hydraulic: the linear fixed-decoupler model of a hydraulic engine mount (rubber
# k_r, b_r in parallel with the upper chamber's compliance C_1 feeding the inertia track of
# inertance I_i and resistance R_i into a soft lower chamber), mapped onto the compression axis
# through the effective piston area A_p: k_t = A_p^2 / C_1, c_t = A_p^2 R_i, m_t = A_p^2 I_i.
# With A_p = 5.0e-3 m^2, C_1 = 6.25e-11 m^5/N, R_i = 1.6e8 N s/m^5, I_i = 4.0e6 kg/m^4
# (docs/hydraulic_mount.md: source and mapping): k_t = 400 kN/m, c_t = 4000 N s/m, m_t = 100 kg;
# the track resonance sqrt(k_t/m_t) is at 10.1 Hz and the loss angle peaks at 53.5 deg near
# 7.9 Hz. The rubber k_r = k_a and b_r = c_a of mounts 1 and 2 are chosen so that at the idle
# firing frequency (25 Hz) their K(w) = Re K* and C_eq(w) = Im K* / w along the compression
# axis equal the focalized rates of Table 4 (840 kN/m, 300 N s/m): the roll mode is decoupled
# around idle, and only there (docs/residual_over_band.png) -- in the large-amplitude regime:
# mounts 1 and 2 have a free decoupler of 0.5 mm half-gap (decoupler_gap_m), which takes the
# idle amplitudes (0.0023 mm per N m of crank torque at 25 Hz: tenths of a mm) so that the track
# carries nothing there; only `frf --torque-amplitude T0` sees it (docs/amplitude_mounts.md).
# Shear rates, positions and orientations as config/focalized.yaml; mounts 3 and 4 are plain
# rubber.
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
      band_hz: [1.0, 80.0]                       # covers the six modes (25-56 Hz)
      evaluation_hz: 25.0                        # idle firing frequency (4 cylinders, 750 rpm)
    frame_id: powertrain
    mount_names: [m1, m2, m3, m4]
    mounts:
      m1:
        position: [0.318, -0.198, -0.094]        # m
        orientation_deg: [30.0, 0.0, 0.0]        # compression axis tilted towards +y
        stiffness: [369150.0, 336000.0, 336000.0]  # N/m: k_a (= k_r), k_b, k_c
        damping: [163.0, 120.0, 120.0]           # N s/m: c_a (= b_r), c_b, c_c
        track: [400000.0, 4000.0, 100.0]         # k_t (N/m), c_t (N s/m), m_t (kg)
        decoupler_gap_m: 0.0005                  # m: free decoupler, half-gap
      m2:
        position: [0.318, 0.198, -0.094]
        orientation_deg: [-30.0, 0.0, 0.0]       # compression axis tilted towards -y
        stiffness: [369150.0, 336000.0, 336000.0]
        damping: [163.0, 120.0, 120.0]
        track: [400000.0, 4000.0, 100.0]
        decoupler_gap_m: 0.0005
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
