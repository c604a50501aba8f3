"""The runtime: message bus, agent lifecycle, robot skill bridge, run trace."""
