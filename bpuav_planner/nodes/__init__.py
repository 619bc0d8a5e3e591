"""ROS 2 glue: the planner node, the scenario publisher, their parameters and the replanning worker."""
