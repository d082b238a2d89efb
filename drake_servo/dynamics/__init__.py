"""The dynamic plant: the robot file's robot as a Drake MultibodyPlant (bodies with masses and
inertias, closed chains, velocity-controlled actuators), in place of the kinematic plant."""
