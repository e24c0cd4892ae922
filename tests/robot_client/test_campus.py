"""End to end on the campus map: three robots, ten parcels, obstacles, robots meeting."""

from __future__ import annotations

import json

from sim.tunnel_map import shipped_map_path

# Ten parcels both ways between Steacie and UC (76 m apart), so robots meet in that tunnel;
# the robots live at docks no parcel uses and go home after each delivery.
UC = "UC (Nideyinan)"
PARCELS = [("Steacie", UC), (UC, "Steacie")] * 5
HOMES = ["Richcraft", "CanalDock", "AzrieliToryDock"]


def campus_with_obstacles() -> dict:
    """The campus map with two more obstacles, in the tunnels these parcels use."""
    data = json.loads(shipped_map_path("carleton").read_text())
    data["obstacles"] += [
        {"near": "Steacie", "dx_m": 30.0, "dy_m": -1.0, "shape": "cylinder", "radius_m": 0.25},
        {"near": "UC", "dx_m": -20.0, "dy_m": 1.0, "shape": "cylinder", "radius_m": 0.2},
    ]
    return data


async def test_three_robots_deliver_ten_parcels_on_the_campus(hermes_run):
    hermes = await hermes_run(map_data=campus_with_obstacles(), seed=3, return_to_dock=True)
    fleet = await hermes.add_fleet(HOMES)
    for pickup, destination in PARCELS:
        await hermes.submit(pickup, destination)

    assert await fleet.run(10_000, until=hermes.all_delivered, check_every_s=20)
    delivered = await hermes.deliveries()
    assert len(delivered) == 10 and all(d["status"] == "delivered" for d in delivered)
    robots = {d["robot_id"] for d in delivered}
    assert len(robots) >= 2  # the fleet shared the work
    assert int(hermes.sim.collisions.sum()) > 0  # the obstacles were met, and got past
