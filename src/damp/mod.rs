//! End Damping: jerk-limited collision avoidance on the speed reference (thesis ch. 4). Issue 5.
