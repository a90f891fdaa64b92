# The vacuum gripper now. header.stamp: the robot clock.
std_msgs/Header header
bool suction          # the vacuum is on
string held_object    # empty: nothing held
