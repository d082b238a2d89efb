# I4R (LIRMM), 4 legs, revolute motors, parallelogram forearms, a nacelle of two halves
# translating along x_b against each other through a rack and pinion of ratio h0 (a length, the
# pinion's radius), the tool turning by θ = T/h0 (thesis Annexe A, Tab. A.1, (A.11)–(A.15)).
# Coordinates (x, y, z, θ) of E.
name: i4r

# Legs as the Par4's. Nacelle: A¹2i = E + c_i − ε_i h0 θ x_b − (H/2) z_pi with
# ε = (1, 1, 0, 0) as in (A.11); h0 = 0.02 m and c_i proposed.
legs:
  - base_point_B: [0.194454, 0.194454, 0.0]
    platform_point: [0.07, 0.07, 0.0]
    length: 0.825
    bar_offset_B: [0.0353553, -0.0353553, 0.0]
    nacelle_lever: 0.02
    actuator: {kind: base_revolute, axis_B: [-0.707107, 0.707107, 0.0], arm_B: [0.265165, 0.265165, 0.0], range: [-0.9, 1.6], assembly: 1}
  - base_point_B: [-0.194454, 0.194454, 0.0]
    platform_point: [-0.07, 0.07, 0.0]
    length: 0.825
    bar_offset_B: [0.0353553, 0.0353553, 0.0]
    nacelle_lever: 0.02
    actuator: {kind: base_revolute, axis_B: [-0.707107, -0.707107, 0.0], arm_B: [-0.265165, 0.265165, 0.0], range: [-0.9, 1.6], assembly: 1}
  - base_point_B: [-0.194454, -0.194454, 0.0]
    platform_point: [-0.07, -0.07, 0.0]
    length: 0.825
    bar_offset_B: [-0.0353553, 0.0353553, 0.0]
    nacelle_lever: 0.0
    actuator: {kind: base_revolute, axis_B: [0.707107, -0.707107, 0.0], arm_B: [-0.265165, -0.265165, 0.0], range: [-0.9, 1.6], assembly: 1}
  - base_point_B: [0.194454, -0.194454, 0.0]
    platform_point: [0.07, -0.07, 0.0]
    length: 0.825
    bar_offset_B: [-0.0353553, -0.0353553, 0.0]
    nacelle_lever: 0.0
    actuator: {kind: base_revolute, axis_B: [0.707107, 0.707107, 0.0], arm_B: [0.265165, -0.265165, 0.0], range: [-0.9, 1.6], assembly: 1}

leg_radius: 0.01  # forearm tube radius, m (proposed)

nacelle: {kind: rack_and_pinion}

camera:
  # Intrinsics: the thesis's camera (§2.2: Marlin 1024×780, αu = αv = 731 px;
  # docs/conventions.md §Camera).
  width: 1024
  height: 780
  alpha_u: 731.0
  alpha_v: 731.0
  u0: 509.0
  v0: 382.0
  # Pose: above the base origin looking down (x_c = x_b, y_c = −y_b, z_c = −z_b), proposed: the
  # orientation of the thesis's camera on the Par4 and for its I4R identification (z_c = −z_b,
  # §2.3, §4.2.2.2; x_c, y_c inferred from Fig. 2.43), raised so that each forearm is seen whole
  # (from the base itself only part of it is). The thesis gives no camera for its I4R servo
  # simulations (Annexe A).
  position_B: [0.0, 0.0, 0.8]
  look_at_B: [0.0, 0.0, -1.0]
  up_B: [0.0, 1.0, 0.0]

goal: [0.05, -0.05, -0.95, 0.0]
start: [0.0, -0.01, -0.99, 0.3]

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
  alpha_i: "the Par4's (thesis §2.3.1: α_i = α + (i−1)π/2 with α ≃ π/4, taken = π/4), kept here"
  dimensions: proposed (the thesis gives none), Quattro-like, base radius 0.275 m, arm l = 0.375 m,
    forearm L = 0.825 m, ball spacing H = 0.10 m (bar offset −(H/2) z_pi, (4.23)), tube radius 0.01 m
  camera.pose: proposed, the orientation of the thesis's Par4 camera (z_c = −z_b, §2.3,
    §4.2.2.2; x_c, y_c inferred from Fig. 2.43); height proposed
  nacelle: thesis (A.11)-(A.13), ε = (1, 1, 0, 0); h0 and c_i proposed
  goal: proposed (the configurations of the thesis's Annexe A trials, Figs. A.6–A.14, are
    not available)
  start: proposed, 7.5 cm and 0.3 rad from the goal
