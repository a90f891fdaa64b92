# One manipulable object now, in the world frame W.
string name
geometry_msgs/Pose pose  # X_WO, m
bool held                # held by the vacuum gripper
