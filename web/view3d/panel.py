"""The GUI panel: the stream's state, the fleet, and the open deliveries."""

from __future__ import annotations

from web.view3d.fleet import FleetState

NO_VALUE = "–"


def status_text(state: FleetState, server_url: str) -> str:
    """One line on the link to the server: live, or disconnected and why."""
    if state.connected:
        return f"**● Live** from {server_url}"
    if state.problem is None:
        return f"**○ Connecting** to {server_url} …"
    return f"**○ Disconnected**: {state.problem}"


def fleet_table(state: FleetState) -> str:
    """The fleet as a Markdown table: name, online, layer, battery, last beacon."""
    rows = ["| Robot | Online | Layer | Battery | Last beacon |", "|---|---|---|---|---|"]
    for robot in state.robots_by_name():
        battery = NO_VALUE if robot.battery is None else f"{round(robot.battery * 100)}%"
        rows.append(f"| {robot.name} | {'yes' if robot.online else 'no'} | "
                    f"{robot.layer or NO_VALUE} | {battery} | {robot.last_beacon or NO_VALUE} |")
    return "\n".join(rows) if state.robots else "No robots yet."


def deliveries_table(state: FleetState) -> str:
    """The open deliveries as a Markdown table: number, status, from, to, robot."""
    names = {robot.id: robot.name for robot in state.robots.values()}
    rows = ["| # | Status | From | To | Robot |", "|---|---|---|---|---|"]
    for d in state.open_deliveries():
        robot = names.get(d.robot_id, NO_VALUE) if d.robot_id is not None else NO_VALUE
        urgent = " (urgent)" if d.priority == "urgent" else ""
        rows.append(f"| {d.id}{urgent} | {d.status.replace('_', ' ')} | {d.pickup} | "
                    f"{d.destination} | {robot} |")
    return "\n".join(rows) if state.deliveries else "No open deliveries."


class FleetPanel:
    """The panel's Markdown blocks, rewritten on every change of the fleet state."""

    def __init__(self, gui, server_url: str) -> None:
        self._server_url = server_url
        gui.configure_theme(control_width="large", show_share_button=False)
        self.status = gui.add_markdown(status_text(FleetState(), server_url))
        with gui.add_folder("Fleet"):
            self.fleet = gui.add_markdown(fleet_table(FleetState()))
        with gui.add_folder("Open deliveries"):
            self.deliveries = gui.add_markdown(deliveries_table(FleetState()))

    def show(self, state: FleetState) -> None:
        """Rewrites the blocks whose text changed."""
        for handle, text in ((self.status, status_text(state, self._server_url)),
                             (self.fleet, fleet_table(state)),
                             (self.deliveries, deliveries_table(state))):
            if handle.content != text:
                handle.content = text
