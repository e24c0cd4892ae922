"""One robot's body-to-agent bridge: perception, the agent architecture, the server link, fleets."""
