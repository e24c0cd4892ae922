"""The tunnel simulator, and the shared tunnel-map format.

Light on purpose: importing `sim` loads nothing. Entry points:
- `sim.tunnel_map` (stdlib only): `load_map`, `parse_map`, `validate_map`, `map_to_dict`,
  `shipped_map_path`; `TunnelMap` with `node`, `buildings`, `tunnel_on`, `side_towards`, ...
- `sim.world.build_world(map) -> World` (walls, obstacles, beacons, docks; `export_geometry()`).
- `sim.simulator.Simulator(world, poses, seed, SimConfig())`: `step()`, `run(seconds, ...)`,
  `robot(i)` -> `RobotHandle` with `cmd_vel`, `dock`, `undock`, `read() -> Readings`;
  `add_robot(pose)`, `snapshot()`.
- `sim.spawn.spawn_poses(map, n)`, `sim.controllers.WallFollower`, `sim.headless.run_headless`.
"""
