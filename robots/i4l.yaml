# I4L (LIRMM), 4 legs, linear motors on two rails along x_b, parallelogram forearms, a
# rack-and-pinion nacelle (thesis Annexe A, Tab. A.2, (A.5)–(A.16)). Coordinates (x, y, z, θ) of E.
# Equal motor motions translate the whole mechanism without changing a leg direction (§3.5.2):
# the direction law cannot observe it.
name: i4l

# Leg i: slider from A0i (its position at q = 0, on a rail at y = ±0.35 m) along x_pi = ±x_b; the
# observed bar of length L = 1.20 m is offset by −(H/2) z_pi. Nacelle: A¹2i = E + c_i − ε_i h0 θ x_b
# − (H/2) z_pi with ε = (1, 1, −1, −1) as in (A.11) (E on the pinion); h0 = 0.02 m and c_i
# proposed.
legs:
  - base_point_B: [0.0, 0.35, 0.0]
    platform_point: [0.07, 0.07, 0.0]
    length: 1.2
    bar_offset_B: [0.0353553, -0.0353553, 0.0]
    nacelle_lever: 0.02
    actuator: {kind: base_slide, axis_B: [1, 0.0, 0.0], range: [0.1, 1.2], assembly: 1}
  - base_point_B: [0.0, 0.35, 0.0]
    platform_point: [-0.07, 0.07, 0.0]
    length: 1.2
    bar_offset_B: [0.0353553, 0.0353553, 0.0]
    nacelle_lever: 0.02
    actuator: {kind: base_slide, axis_B: [-1, 0.0, 0.0], range: [0.1, 1.2], assembly: 1}
  - base_point_B: [0.0, -0.35, 0.0]
    platform_point: [-0.07, -0.07, 0.0]
    length: 1.2
    bar_offset_B: [-0.0353553, 0.0353553, 0.0]
    nacelle_lever: -0.02
    actuator: {kind: base_slide, axis_B: [-1, 0.0, 0.0], range: [0.1, 1.2], assembly: 1}
  - base_point_B: [0.0, -0.35, 0.0]
    platform_point: [0.07, -0.07, 0.0]
    length: 1.2
    bar_offset_B: [-0.0353553, -0.0353553, 0.0]
    nacelle_lever: -0.02
    actuator: {kind: base_slide, axis_B: [1, 0.0, 0.0], range: [0.1, 1.2], assembly: 1}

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
  # orientation of the thesis's camera on the Par4 (z_c = −z_b, §2.3, §4.2.2.2; x_c, y_c inferred
  # from Fig. 2.43), raised so that each forearm is seen whole (from the base itself only
  # part of it is). The thesis gives no camera for its I4L simulations (Annexe A).
  position_B: [0.0, 0.0, 1.6]
  look_at_B: [0.0, 0.0, -1.0]
  up_B: [0.0, 1.0, 0.0]

goal: [0.05, -0.05, -0.95, 0.0]
start: [0.0, -0.01, -0.99, 0.3]

# Dynamic model (drake_servo.dynamics, docs/dynamics.md; --plant dynamic): proposed, the thesis
# gives no masses, inertias or drive gains; linear-motor carriages, carbon parallelogram bars. Each
# actuated joint tracks its commanded velocity with a PI loop τ = Kp (q̇* − q̇) + Ki ∫(q̇* − q̇) dt
# limited to ±effort_limit (N·s/m, N/m, N),
# on velocity set-points of at most velocity_limit (m/s; scaled down together beyond it).
dynamics:
  time_step: 0.001
  platform: {mass: 1.0}
  actuated_body: {mass: 2.0}
  observed_element: {mass: 0.4}
  joint_loop:
    proportional_gain: 400.0
    integral_gain: 80000.0
    effort_limit: 500.0
    velocity_limit: 2.0
  # Friction in the actuated joints (N·s/m, N, N, m/s): viscous, Coulomb, breakaway, Stribeck velocity.
  friction: {viscous: 10.0, coulomb: 5.0, static: 7.0, stribeck_velocity: 0.01}

sources:
  dynamics: proposed (masses, inertias, drive gains; the thesis gives none)
  rails: proposed, at y = ±0.35 m, z = 0, x_p = (+x_b, −x_b, −x_b, +x_b); L = 1.20 m, H = 0.10 m
    (bar offset −(H/2) z_pi with z_pi as the Par4's), tube radius 0.01 m
  nacelle: thesis (A.11)-(A.13), ε = (1, 1, −1, −1); h0 and c_i proposed
  camera.pose: as the Par4's, higher for the wider rails (proposed)
  goal: proposed (the configurations of the thesis's Annexe A trials, Figs. A.6–A.14, are
    not available)
  start: proposed, 7.5 cm and 0.3 rad from the goal
