# A manipulable object's static attributes (the paper's Table I), in the object's own frame O.
string name
string color
geometry_msgs/Vector3 size         # box extents along O's axes, m
geometry_msgs/Point centroid       # in O, m
geometry_msgs/Point[] affordances  # candidate grasp / reference points in O, m
geometry_msgs/Point[] mesh         # surface points (corners) in O, m
float64 mass                       # kg
