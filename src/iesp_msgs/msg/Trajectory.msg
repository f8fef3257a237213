# The required path, from the scenario to the driver, on /scenario/trajectory
# (reliable, transient local: a late subscriber still gets it).

# stamp = time of publication; frame_id = "map"
std_msgs/Header header
# start pose of the path in the map frame: [m], [m], [rad]
float64 x0
float64 y0
float64 psi0
# the pieces, in driving order (the paper uses a sequence of four parametric bends)
TrajectorySegment[] segments
