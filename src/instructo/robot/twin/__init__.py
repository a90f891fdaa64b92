"""The Drake digital twin of a Franka Panda with a vacuum gripper."""
