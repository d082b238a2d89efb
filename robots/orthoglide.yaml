# Orthoglide (IRCCyN), a translational 3-DOF robot, three orthogonal linear actuators, parallelogram
# forearms (thesis Annexe B, Tab. B.1, (B.1)–(B.8)). Coordinates (x, y, z) of E.
name: orthoglide

# Leg i: slider from A0i (the observed bar's upper joint at q = 0) along x_pi = x, y, z; observed
# bar of length L = 0.31 m to the platform joint E + a_i. At the isotropic point E = 0 every bar
# is along its actuator (u_i = x_pi), q = 0.2 m and D_inv = I (proposed layout).
legs:
  - base_point_B: [-0.56, 0.04, 0.0]
    platform_point: [-0.05, 0.04, 0.0]
    length: 0.31
    actuator: {kind: base_slide, axis_B: [1, 0.0, 0.0], range: [0.0, 0.45], assembly: -1}
  - base_point_B: [0.0, -0.56, 0.04]
    platform_point: [0.0, -0.05, 0.04]
    length: 0.31
    actuator: {kind: base_slide, axis_B: [0.0, 1, 0.0], range: [0.0, 0.45], assembly: -1}
  - base_point_B: [0.04, 0.0, -0.56]
    platform_point: [0.04, 0.0, -0.05]
    length: 0.31
    actuator: {kind: base_slide, axis_B: [0.0, 0.0, 1], range: [0.0, 0.45], assembly: -1}

leg_radius: 0.01  # bar radius, m (proposed)

nacelle: {kind: translating}

camera:
  # Intrinsics: the thesis's camera (§2.2: Marlin 1024×780, αu = αv = 731 px;
  # docs/conventions.md §Camera).
  width: 1024
  height: 780
  alpha_u: 731.0
  alpha_v: 731.0
  u0: 509.0
  v0: 382.0
  # Pose: proposed. Chosen so that no limb passes near the pixel origin (u, v) = (0, 0) over the
  # workspace: there the image normal (3.7) of a line swings by π, and e = n × n* (3.55) with it.
  position_B: [0.7, 0.0, 0.7]
  look_at_B: [-0.1, -0.1, -0.1]
  up_B: [0.0, 0.0, 1.0]

# The dot target of the pose law (the pattern of §2.2; its mounting proposed), 7 cm above the
# platform frame: clear of the platform (its joint centres reach 4 cm above E).
target: {position_E: [0.0, 0.0, 0.07]}

# Goal and start: the thesis's Essai 1 of Annexe B (Figs. B.3 and B.4, the same trial without and
# with noise), bE = (0.1, 0.1, 0) to bE = (0, 0, 0); the values are printed with Fig. B.4.
goal: [0.0, 0.0, 0.0]
start: [0.1, 0.1, 0.0]

# Dynamic model (drake_servo.dynamics, docs/dynamics.md; --plant dynamic): proposed, the thesis
# gives no masses, inertias or drive gains; linear-motor carriages, light parallelogram bars. Each
# actuated joint tracks its commanded velocity with a PI loop τ = Kp (q̇* − q̇) + Ki ∫(q̇* − q̇) dt
# limited to ±effort_limit (N·s/m, N/m, N),
# on velocity set-points of at most velocity_limit (m/s; scaled down together beyond it).
dynamics:
  time_step: 0.001
  platform: {mass: 0.8}
  actuated_body: {mass: 1.5}
  observed_element: {mass: 0.3}
  joint_loop:
    proportional_gain: 300.0
    integral_gain: 60000.0
    effort_limit: 300.0
    velocity_limit: 1.0
  # Friction in the actuated joints (N·s/m, N, N, m/s): viscous, Coulomb, breakaway, Stribeck velocity.
  friction: {viscous: 10.0, coulomb: 5.0, static: 7.0, stribeck_velocity: 0.01}

sources:
  dynamics: proposed (masses, inertias, drive gains; the thesis gives none)
  architecture: thesis Annexe B, Tab. B.1
  dimensions: proposed (the thesis gives none); L = 0.31 m, slider origins, bar offsets 0.04 m
  camera.pose: proposed (limbs at least 200 px from the pixel origin around the goal)
  goal, start: thesis Annexe B, Essai 1 (Figs. B.3–B.4; the configurations printed with Fig. B.4)
