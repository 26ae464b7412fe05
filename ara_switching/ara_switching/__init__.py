"""ARA switching control: the paper's switching control as a mission state machine, and its node."""
