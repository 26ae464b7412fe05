"""ara_magnet: the ARA robot's low level on the host: serial protocol, bridge node, fake Arduino."""
