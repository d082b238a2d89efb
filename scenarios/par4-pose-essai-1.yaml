# The Par4's pose servo on the thesis's first trial (its start and goal, robot file's trials).
robot: par4
trial: essai-1
law: {name: pose, gain: 1.0}
