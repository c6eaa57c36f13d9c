"""Agents: SB3 training, baseline controllers and the controller benchmark."""
