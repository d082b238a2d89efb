# The leg-limb servo of the Gough-Stewart (3.70–3.74) from the robot file's start, λ = 1 1/s.
# drake-servo simulate --scenario scenarios/gough-stewart-limbs.yaml
robot: gough-stewart
law: {name: limbs, gain: 1.0}
