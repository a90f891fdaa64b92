# Every object at one instant. header.stamp: the robot clock (the twin's simulated time);
# header.frame_id: the world frame. Published last of the observation topics, with the same stamp
# as joint_states, tip_pose and vacuum.
std_msgs/Header header
ObjectState[] objects
