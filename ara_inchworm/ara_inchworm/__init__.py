"""ARA inch-worm: robot model, IK, collision checking, OMPL planning and the jump sequence."""
