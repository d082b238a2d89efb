# Gough-Stewart platform: 6 legs of variable length, a prismatic actuator in each, spherical
# joints at both ends (thesis §2.2.1, §4.1, Tab. 4.1).
#
# The thesis gives no dimensions of its Deltalab platform (§2.2); the geometry below is a
# semi-regular hexagon pair of desktop size, proposed (see `sources`). The camera intrinsics are
# the thesis's.
name: gough-stewart

# Leg i joins the base joint centre A1i = base_point_B (base frame B, z up) to the platform joint
# centre A2i = platform_point (platform frame E); its length is the actuated joint (m).
# Base: radius 0.30 m, pairs at 0°, 120°, 240° ± 15°. Platform: radius 0.15 m, pairs at
# 60°, 180°, 300° ± 15°. Stroke: 0.487 m at the goal ± 0.14 m.
legs:
  - base_point_B: [0.289778, -0.077646, 0.0]
    platform_point: [0.106066, -0.106066, 0.0]
    actuator: {kind: leg_length, range: [0.36, 0.64]}
  - base_point_B: [0.289778, 0.077646, 0.0]
    platform_point: [0.106066, 0.106066, 0.0]
    actuator: {kind: leg_length, range: [0.36, 0.64]}
  - base_point_B: [-0.077646, 0.289778, 0.0]
    platform_point: [0.038823, 0.144889, 0.0]
    actuator: {kind: leg_length, range: [0.36, 0.64]}
  - base_point_B: [-0.212132, 0.212132, 0.0]
    platform_point: [-0.144889, 0.038823, 0.0]
    actuator: {kind: leg_length, range: [0.36, 0.64]}
  - base_point_B: [-0.212132, -0.212132, 0.0]
    platform_point: [-0.144889, -0.038823, 0.0]
    actuator: {kind: leg_length, range: [0.36, 0.64]}
  - base_point_B: [-0.077646, -0.289778, 0.0]
    platform_point: [0.038823, -0.144889, 0.0]
    actuator: {kind: leg_length, range: [0.36, 0.64]}

leg_radius: 0.015  # leg radius, m (proposed; the thesis gives no size of its jacks, Fig. 4.3)

nacelle: {kind: rigid}  # one solid: 6 DOF

camera:
  # Intrinsics: the thesis's camera (§2.2: Marlin 1024×780, 4.8 mm lens; docs/conventions.md
  # §Camera).
  width: 1024
  height: 780
  alpha_u: 731.0
  alpha_v: 731.0
  u0: 509.0
  v0: 382.0
  # Pose: fixed in B, 1 m from the point (0, 0, 0.22) m, 25° above the base plane, chosen so
  # that the rendered images show every leg with no leg hiding another (a search over camera
  # poses: 119 of 120 legs tracked over 20 poses around the goal; limbs ≥ 300 px from pixel
  # (0, 0), where the pixel-frame normal (3.7) is ill-conditioned).
  position_B: [0.4532, -0.7849, 0.6426]
  look_at_B: [0.0, 0.0, 0.22]
  up_B: [0.0, 0.0, 1.0]

# Platform poses of E in B: [x, y, z, roll, pitch, yaw] (m, rad).
# The dot target of the pose law (the thesis's, §2.2: 9 white discs on black, on the platform's
# inner face); its mounting is proposed: 8 cm above the platform, tilted to face the camera (its
# normal at 57° from z_E): seen edge-on, a flat target's dots would be too thin.
target: {position_E: [0.0, 0.0, 0.09], rpy_E: [0.9328, 0.4343, 0.2212], pitch: 0.05, dot_radius: 0.0075}

goal: [0.0, 0.0, 0.45, 0.0, 0.0, 0.0]  # centred, platform level (leg length 0.487 m)
# Start: 9.9 cm and 15.7° from the goal (proposed; the thesis's pose-servo experiments on the real
# platform start 33–113 mm and 1.4–23.9° from their goals, §2.2.3.2, Tab. 2.1–2.8).
start: [0.06, -0.05, 0.39, 0.10, -0.15, 0.20]

# Dynamic model (drake_servo.dynamics, docs/dynamics.md; --plant dynamic): proposed, the thesis
# gives no masses, inertias or drive gains; a desktop platform: an aluminium plate, electric jacks.
# Each actuated joint tracks its commanded velocity with a PI loop τ = Kp (q̇* − q̇) + Ki ∫(q̇* −
# q̇) dt limited to ±effort_limit (N·s/m, N/m, N),
# on velocity set-points of at most velocity_limit (m/s; scaled down together beyond it).
dynamics:
  time_step: 0.001
  platform: {mass: 1.5}
  actuated_body: {mass: 0.6}
  observed_element: {mass: 0.3}
  jack_lengths: [0.40, 0.40]  # cylinder from A1i, rod from A2i, m
  joint_loop:
    proportional_gain: 200.0
    integral_gain: 40000.0
    effort_limit: 200.0
    velocity_limit: 0.3
  # Friction in the actuated joints (N·s/m, N, N, m/s): viscous, Coulomb, breakaway, Stribeck velocity.
  friction: {viscous: 20.0, coulomb: 10.0, static: 15.0, stribeck_velocity: 0.01}

sources:
  dynamics: proposed (masses, inertias, drive gains; the thesis gives none)
  legs: proposed, dimensions of a desktop Gough-Stewart platform (the thesis gives none)
  camera.intrinsics: thesis §2.2 (1024×780 px, αu = αv = 731 px, (509, 382)); docs/conventions.md §Camera
  camera.pose: "chosen here: every leg seen, none hiding another, in rendered images"
  target: mounting proposed (the thesis's pattern, 9 white discs on black, is on the inner face of
    the platform, §2.2)
  goal: centred level pose, chosen here
  start: chosen here, 9.9 cm and 15.7° from the goal, within the range of the thesis's experiments
    on the real platform (33–113 mm, 1.4–23.9°, §2.2.3.2, Tab. 2.1–2.8)
