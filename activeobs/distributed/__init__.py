"""Agents as separate processes over Zenoh, in lockstep with the simulator's clock."""
