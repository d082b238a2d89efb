# Par4 (Adept Quattro; LIRMM/Fatronik), 4 legs, revolute motors, parallelogram forearms, an
# articulated nacelle whose two halves turn a link by θ, amplified to a tool rotation −3θ
# (thesis §2.3, §4.2, Tab. 4.2, (2.45)–(2.58), (4.14)–(4.22)). Coordinates (x, y, z, θ) of D24.
name: par4

# Leg i: motor axis z_pi through A0i; arm A0i→A1i of length l; the observed bar [A¹1i A¹2i] of the
# forearm (length L) is offset by −(H/2) z_pi from the arm end and the nacelle joint (4.23).
# Nacelle: A¹2i = D24 + ε_i h y_e(θ) + c_i − (H/2) z_pi with ε = (1, 1, 0, 0) as in (2.49) (legs
# 1, 2 on D21 = D24 + h y_e, legs 3, 4 on D24); h = 0.10 m and the joint offsets c_i proposed.
legs:
  - base_point_B: [0.194454, 0.194454, 0.0]
    platform_point: [0.07, 0.02, 0.0]
    length: 0.825
    bar_offset_B: [0.0353553, -0.0353553, 0.0]
    nacelle_lever: 0.1
    actuator: {kind: base_revolute, axis_B: [-0.707107, 0.707107, 0.0], arm_B: [0.265165, 0.265165, 0.0], range: [-0.9, 1.6], assembly: 1}
  - base_point_B: [-0.194454, 0.194454, 0.0]
    platform_point: [-0.07, 0.02, 0.0]
    length: 0.825
    bar_offset_B: [0.0353553, 0.0353553, 0.0]
    nacelle_lever: 0.1
    actuator: {kind: base_revolute, axis_B: [-0.707107, -0.707107, 0.0], arm_B: [-0.265165, 0.265165, 0.0], range: [-0.9, 1.6], assembly: 1}
  - base_point_B: [-0.194454, -0.194454, 0.0]
    platform_point: [-0.07, -0.02, 0.0]
    length: 0.825
    bar_offset_B: [-0.0353553, 0.0353553, 0.0]
    nacelle_lever: 0.0
    actuator: {kind: base_revolute, axis_B: [0.707107, -0.707107, 0.0], arm_B: [-0.265165, -0.265165, 0.0], range: [-0.9, 1.6], assembly: 1}
  - base_point_B: [0.194454, -0.194454, 0.0]
    platform_point: [0.07, -0.02, 0.0]
    length: 0.825
    bar_offset_B: [-0.0353553, -0.0353553, 0.0]
    nacelle_lever: 0.0
    actuator: {kind: base_revolute, axis_B: [0.707107, 0.707107, 0.0], arm_B: [0.265165, -0.265165, 0.0], range: [-0.9, 1.6], assembly: 1}

leg_radius: 0.01  # forearm tube radius, m (proposed)

nacelle: {kind: rotating_link, tool_rotation_ratio: -3.0}  # β = −κθ, κ = 3 (thesis §2.3.1, §4.2.2)

camera:
  # Intrinsics: the thesis's camera (§2.2: Marlin 1024×780, αu = αv = 731 px;
  # docs/conventions.md §Camera).
  width: 1024
  height: 780
  alpha_u: 731.0
  alpha_v: 731.0
  u0: 509.0
  v0: 382.0
  # Pose: above the base origin looking down (x_c = x_b, y_c = −y_b, z_c = −z_b). z_c = −z_b is the
  # thesis's (§2.3, Fig. 2.36; « placée verticalement sur la base », §4.2.2.2); x_c = x_b and
  # y_c = −y_b are inferred from the axes of Fig. 2.43; the height is proposed, raised so that each
  # forearm is seen whole in both of the thesis's trials below (from the base itself only part of
  # it is; at 0.8 m the forearms leave the image in Essai 1, whose platform is 0.45 m higher).
  position_B: [0.0, 0.0, 1.3]
  look_at_B: [0.0, 0.0, -1.0]
  up_B: [0.0, 1.0, 0.0]

goal: [0.051, 0.02, -1, 0.086]
start: [0.05, -0.05, -0.98, 0.0]

# The thesis's two pose-servo experiments on the real Par4 (§2.3.3), with the errors it reports
# (mm; degrees, as printed: Tab. 2.11, 2.12).
trials:
  essai-1:
    start: [0.051, -0.05, -0.667, 0.0]
    goal: [0.052, -0.049, -0.534, 0.0]
    law: pose
    gain: 0.1
    source: "thesis §2.3.3, Fig. 2.44 and Tab. 2.11: a pure translation (≈ 133 mm along z), λ = 0.1"
    reported: {initial_translation_mm: 132, initial_rotation_deg: -0.26, final_translation_mm: 0.2, final_rotation_deg: -0.02}
  essai-2:
    start: [0.05, -0.05, -0.98, 0.0]
    goal: [0.051, 0.02, -1.0, 0.086]
    law: pose
    gain: 0.1
    source: "thesis §2.3.3, Fig. 2.45 and Tab. 2.12: translations along the three axes and θ = 0.086 rad, λ = 0.1"
    reported: {initial_translation_mm: 75.32, initial_rotation_deg: -14.8625, final_translation_mm: 1, final_rotation_deg: -1.1345}

# Dynamic model (drake_servo.dynamics, docs/dynamics.md; --plant dynamic): proposed, the thesis
# gives no masses, inertias or drive gains; geared motors, aluminium arms, carbon parallelogram
# bars (of the Quattro's kind). Each actuated joint tracks its commanded velocity with a PI loop τ
# = Kp (q̇* − q̇) + Ki ∫(q̇* − q̇) dt limited to ±effort_limit (N·m·s/rad, N·m/rad, N·m),
# on velocity set-points of at most velocity_limit (rad/s; scaled down together beyond it).
dynamics:
  time_step: 0.001
  platform: {mass: 1.0}
  actuated_body: {mass: 1.0}
  observed_element: {mass: 0.4}
  joint_loop:
    proportional_gain: 30.0
    integral_gain: 7200.0
    effort_limit: 150.0
    velocity_limit: 20.0
  # Friction in the actuated joints (N·m·s/rad, N·m, N·m, rad/s): viscous, Coulomb, breakaway, Stribeck velocity.
  friction: {viscous: 0.5, coulomb: 1.0, static: 1.5, stribeck_velocity: 0.01}

sources:
  dynamics: proposed (masses, inertias, drive gains; the thesis gives none)
  alpha_i: "thesis §2.3.1: α_i = α + (i−1)π/2 with α ≃ π/4, taken = π/4"
  dimensions: proposed (the thesis gives none), Quattro-like, base radius 0.275 m, arm l = 0.375 m,
    forearm L = 0.825 m, ball spacing H = 0.10 m (bar offset −(H/2) z_pi, (4.23)), tube radius 0.01 m
  camera.pose: z_c = −z_b as in the thesis (§2.3, §4.2.2.2); x_c, y_c inferred from Fig. 2.43;
    height proposed (1.3 m above the base, so that both trials keep every forearm in the image)
  nacelle: thesis ε_i (2.49), κ = 3 (§2.3.1); h and c_i proposed
  goal: the goal of the thesis's Essai 2 of the pose servo on the real Par4 (§2.3.3, Fig. 2.45),
    D24 = (0.051, 0.02, −1), θ = 0.086 rad
  start: the start of that experiment (§2.3.3, Fig. 2.45), D24 = (0.05, −0.05, −0.98), θ = 0
  trials: the thesis's Essai 1 and Essai 2 (§2.3.3, Fig. 2.44, 2.45) with their reported errors
    (Tab. 2.11, 2.12)
