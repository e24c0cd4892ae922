"""The tunnel simulator and the shared tunnel-map format (`sim.tunnel_map`, stdlib only)."""
