# The Gough-Stewart platform of gough-stewart.yaml seen by a central omnidirectional camera on
# the base's axis looking up at the legs (proposed). The thesis's perspectives cite leg servoing
# of the Gough-Stewart with an omnidirectional camera ([TMAM07]) and identification of its base
# points with one ([DHAAM06], Fig. 4.38) without describing the set-up (§Perspectives;
# docs/omni.md). Everything but the camera and the target is the Gough-Stewart file's.
name: gough-stewart-omni
extends: gough-stewart

camera:
  # The unified (sphere) model, docs/conventions.md §Camera: a hyperbolic-mirror-like ξ = 0.8,
  # seeing from its axis to 105° (15° below the horizon), the image disc of radius 357 px at
  # 105° inside a 1024×768 image (proposed: the thesis describes no such camera).
  model: unified
  xi: 0.8
  field_of_view_deg: [0.0, 105.0]
  width: 1024
  height: 768
  alpha_u: 200.0
  alpha_v: 200.0
  u0: 512.0
  v0: 384.0
  # Pose: on the base's axis, 2 cm above the base plane, looking up; image x along the base's x.
  position_B: [0.0, 0.0, 0.02]
  look_at_B: [0.0, 0.0, 1.0]
  up_B: [0.0, -1.0, 0.0]

# The dot target under the platform, facing the camera below it (proposed).
target: {position_E: [0.0, 0.0, -0.02], rpy_E: [3.141593, 0.0, 0.0], pitch: 0.06, dot_radius: 0.02}

sources:
  camera.intrinsics: proposed (a central omnidirectional camera, ξ = 0.8, 0–105° from its axis)
  target: "proposed: the parent's pattern under the platform, facing the camera"
  camera.pose: "proposed: on the base's axis looking up at the legs (the thesis's perspectives cite omnidirectional leg servoing of the Gough-Stewart, [TMAM07], without its set-up)"
