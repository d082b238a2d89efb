# The limb servo on images rendered by Drake's VTK engine (no display needed), supersampled 2×.
robot: gough-stewart
law: {name: limbs, gain: 2.0}
camera: !RenderedCameraConfig {renderer: vtk, supersampling: 2}
run: {duration: 1.0}
