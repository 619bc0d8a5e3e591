"""Planning glue without ROS: the compromise among the common-Pareto paths and the request builder."""
