# I4R (LIRMM), 4 legs, revolute motors, parallelogram forearms, a nacelle of two halves
# translating along x_b against each other through a rack and pinion of radius h0, the tool
# turning by θ = T/h0 (thesis Annexe A, Tab. A.1, (A.11)–(A.15)). Coordinates (x, y, z, θ) of E.
name: i4r

# Legs as the Par4's. Nacelle: A¹2i = E + c_i − ε_i h0 θ x_b − (H/2) z_pi with h0 = 0.02 m,
# ε = (1, 1, 0, 0) (A.11); c_i proposed.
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
  # Pose: above the base origin looking down (x_c = x_b, y_c = −y_b, z_c = −z_b): the thesis's
  # orientation, "placée verticalement sur la base" (§4.2.2.2, inferred from Fig. 2.43's axes),
  # raised so that each forearm is seen whole (from the base itself only part of it is).
  position_B: [0.0, 0.0, 0.8]
  look_at_B: [0.0, 0.0, -1.0]
  up_B: [0.0, 1.0, 0.0]

goal: [0.05, -0.05, -0.95, 0.0]
start: [0.0, -0.01, -0.99, 0.3]

sources:
  alpha_i: "thesis §2.3.1 (Fig. 2.39), α_i = π/4 + (i−1)π/2"
  dimensions: proposed (the thesis gives none), Quattro-like, base radius 0.275 m, arm l = 0.375 m,
    forearm L = 0.825 m, ball spacing H = 0.10 m (bar offset −(H/2) z_pi, (4.23)), tube radius 0.01 m
  camera.pose: orientation inferred from Fig. 2.43 (looking down); height proposed
  nacelle: thesis (A.11)-(A.13), ε = (1, 1, 0, 0); h0 and c_i proposed
  goal: proposed (the Annexe A poses were lost with the figures)
  start: proposed, 6.5 cm and 0.3 rad from the goal
