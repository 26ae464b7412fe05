"""ara_sim: a simulated steel structure, robot base and RGB-D camera for the ARA control stack.

Core (no rclpy): :mod:`ara_sim.world` (structure from YAML), :mod:`ara_sim.texture` (paint, rust,
markers), :mod:`ara_sim.camera` (virtual Xtion), :mod:`ara_sim.robot` (base pose on the world, moved
by ara_mobile's wheel plant). Node: :mod:`ara_sim.sim_world_node`.
"""
