"""The only package that imports pybullet: scene, robot, cameras, grasp constraint, stepping."""
