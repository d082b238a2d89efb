# The limb servo seeing noisy limbs (0.2°, the thesis's simulations, §4.3.3) through a camera
# sampled at 25 Hz (our choice) with one frame of latency.
robot: gough-stewart
law: {name: limbs, gain: 1.0}
camera: !AnalyticCameraConfig {sampled: true}
noise: {limb_noise_deg: 0.2, seed: 3}
sampling: {frame_rate_hz: 25.0, latency_frames: 1}
run: {duration: 4.0, tolerance: 1.0e-3}
