# The limb servo driving the robot file's MultibodyPlant through its joints' velocity loops.
robot: gough-stewart
law: {name: limbs, gain: 1.0}
plant: !DynamicPlantConfig {friction: true}
run: {duration: 2.0}
