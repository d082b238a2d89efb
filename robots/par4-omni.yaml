# The Par4 of par4.yaml seen by a central omnidirectional camera at the centre of its base looking
# down, which sees the forearms all around it and the nacelle below (the omnidirectional camera
# of the thesis's perspectives, §Perspectives; docs/omni.md). Everything but the camera is the
# Par4 file's; the thesis's trials are not: they were run with its perspective camera.
name: par4-omni
extends: par4

camera:
  # The unified (sphere) model, docs/conventions.md §Camera: ξ = 0.8, seeing from its axis to
  # 110° (20° above its horizon, where the raised arms' ends go), the image disc of radius 554 px at
  # 110° inside a 1536×1152 image (proposed: the thesis describes no such camera). The forearms
  # are thin: at 1024×768 (f = 180 px) they were 2.4 px wide and their limbs measured to 0.18°
  # (docs/omni.md).
  model: unified
  xi: 0.8
  field_of_view_deg: [0.0, 110.0]
  width: 1536
  height: 1152
  alpha_u: 270.0
  alpha_v: 270.0
  u0: 768.0
  v0: 576.0
  # Pose: on the base's axis 15 cm above its plane, looking down between the motors (x_c = x_b,
  # y_c = −y_b, z_c = −z_b, as par4.yaml's); lower, the raised arms' ends leave its field of view.
  position_B: [0.0, 0.0, 0.15]
  look_at_B: [0.0, 0.0, -1.0]
  up_B: [0.0, 1.0, 0.0]

trials: {}

sources:
  camera.intrinsics: proposed (a central omnidirectional camera, ξ = 0.8, 0–110° from its axis)
  camera.pose: "proposed: on the base's axis, 15 cm above it, looking down at the forearms and the nacelle"
  trials: none (the thesis's Par4 trials, par4.yaml's, were run with its perspective camera)
