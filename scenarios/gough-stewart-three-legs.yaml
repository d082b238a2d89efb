# The limb servo observing legs 1, 3 and 5 only (the others follow from the joint sensors).
robot: gough-stewart
law: {name: limbs, gain: 2.0, legs: [1, 3, 5]}
