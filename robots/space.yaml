# Space robot: 6 DOF, 3 legs of variable length on universal joints, two actuators per leg: the
# leg length r1i and the first angle α1i of the universal joint at A1i (thesis §4.3, Tab. 4.3,
# (4.32)–(4.46)). Coordinates (x, y, z, roll, pitch, yaw) of E.
name: space

# A1i = (cos α_i, sin α_i, 0) in B and A2i = (cos α_i, sin α_i, 0) in E, α_i = (i−1)2π/3 (4.32).
# The motorised universal-joint axis is radial (proposed: a tangential one is singular at the
# symmetric home pose); the leg is vertical at α1i = β1i = 0.
legs:
  - base_point_B: [1, 0.0, 0.0]
    platform_point: [1, 0.0, 0.0]
    actuator: {kind: leg_length, range: [0.6, 1.4]}
    second_actuator:
      kind: universal_base_axis
      axis_B: [1, 0.0, 0.0]
      zero_direction_B: [0.0, 0.0, 1.0]
      range: [-0.8, 0.8]
  - base_point_B: [-0.5, 0.866025, 0.0]
    platform_point: [-0.5, 0.866025, 0.0]
    actuator: {kind: leg_length, range: [0.6, 1.4]}
    second_actuator:
      kind: universal_base_axis
      axis_B: [-0.5, 0.866025, 0.0]
      zero_direction_B: [0.0, 0.0, 1.0]
      range: [-0.8, 0.8]
  - base_point_B: [-0.5, -0.866025, 0.0]
    platform_point: [-0.5, -0.866025, 0.0]
    actuator: {kind: leg_length, range: [0.6, 1.4]}
    second_actuator:
      kind: universal_base_axis
      axis_B: [-0.5, -0.866025, 0.0]
      zero_direction_B: [0.0, 0.0, 1.0]
      range: [-0.8, 0.8]

leg_radius: 0.06  # leg radius, m (proposed)

nacelle: {kind: rigid}

camera:
  # Intrinsics: the thesis's camera (§2.2: Marlin 1024×780, αu = αv = 731 px;
  # docs/conventions.md §Camera).
  width: 1024
  height: 780
  alpha_u: 731.0
  alpha_v: 731.0
  u0: 509.0
  v0: 382.0
  # Pose: proposed, above the robot: the best conditioned limb matrix N at the goal among the
  # camera poses about the earlier proposal (at -0.73, -0.74, 2.29, looking at 0, 0, 0.5) that
  # keep both ends of every leg at least 40 px inside the image along the start–goal path
  # (python studies/camera_search.py --robot space --margin-px 40 --position=-0.73,-0.74,2.29
  # --look-at 0,0,0.5). The earlier camera saw the legs whole with an end 4 px from the border,
  # which the 0.2° limb noise pushed out of the image: every noisy run stopped within 1.5 s.
  position_B: [-0.445, -0.645, 2.738]
  look_at_B: [0.0, 0.0, 0.6]
  up_B: [0.0, 0.0, 1.0]

# With the legs parallel (home pose, yaw 0) the limbs cannot see vz, ωx, ωy (the legs slide
# along their own axes): the goal is turned by 0.6 rad so that the legs lean (proposed).
goal: [0.0, 0.0, 1.0, 0.0, 0.0, 0.6]
# Start: 8.7 cm and 6.4° from the goal (proposed). The limb law's domain of convergence is small
# on this robot: three legs seen from about 2.3 m give cond(N) ≈ 670 at the goal
# (studies/camera_search.py); with the earlier camera, a start 8.7 cm and 11° away (roll 0.087,
# yaw +0.175) lost leg 1 from the image.
start: [0.05, -0.05, 0.95, 0.05, 0.0, 0.7]

# Dynamic model (drake_servo.dynamics, docs/dynamics.md; --plant dynamic): proposed, the thesis
# gives no masses, inertias or drive gains; metre-size jacks on motorised universal joints. Each
# actuated joint tracks its commanded velocity with a PI loop τ = Kp (q̇* − q̇) + Ki ∫(q̇* − q̇) dt
# limited to ±effort_limit (N·s/m, N/m, N),
# on velocity set-points of at most velocity_limit (m/s; scaled down together beyond it).
dynamics:
  time_step: 0.001
  platform: {mass: 3.0}
  actuated_body: {mass: 1.0}
  observed_element: {mass: 0.5}
  jack_lengths: [0.80, 0.80]  # cylinder from A1i, rod from A2i, m
  joint_loop:
    proportional_gain: 300.0
    integral_gain: 60000.0
    effort_limit: 400.0
    velocity_limit: 0.3
  # The universal joint's motor (N·m·s/rad, N·m/rad, N·m, rad/s):
  second_joint_loop:
    proportional_gain: 50.0
    integral_gain: 10000.0
    effort_limit: 200.0
    velocity_limit: 3.0
  # Friction in the actuated joints (N·s/m, N, N, m/s): viscous, Coulomb, breakaway, Stribeck velocity.
  friction: {viscous: 30.0, coulomb: 15.0, static: 22.0, stribeck_velocity: 0.01}
  second_friction: {viscous: 1.0, coulomb: 2.0, static: 3.0, stribeck_velocity: 0.01}

sources:
  dynamics: proposed (masses, inertias, drive gains; the thesis gives none)
  geometry: thesis (4.32) (unit circles, α_i = (i−1)2π/3); units taken as metres
  second_actuator: radial motorised axis proposed (the thesis's text does not give the axis, and
    its Figs. 4.28–4.30 are not available); α̇1i computed
    with the factor 1/cos β1i that (4.44)–(4.46) omit
  leg_radius, camera.pose, goal, start: proposed (the thesis gives no radius and no camera; the
    configurations of its Space trials, Figs. 4.31–4.36, are not available)
