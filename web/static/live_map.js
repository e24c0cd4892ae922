// The live map: robots moved by the server's stream (/api/v1/stream), routes on hover or click.
"use strict";
(function () {
  const SVG = "http://www.w3.org/2000/svg";
  const data = JSON.parse(document.getElementById("live-data").textContent);
  const svg = document.getElementById("tunnel-map");
  const layer = document.getElementById("robots");
  const routeLine = document.getElementById("route-line");
  const detail = document.getElementById("robot-detail");
  const liveState = document.getElementById("live-state");
  const robots = new Map(data.robots.map((r) => [r.id, r]));
  const trips = new Map(Object.entries(data.trips));
  const unit = parseFloat(svg.dataset.unit);
  let selected = null;

  // Control and bidirectional characters shown as code points, as the server's pages do.
  const HIDDEN = /[\u0000-\u001f\u007f-\u009f\u00ad\u061c\u200b-\u200f\u2028-\u202e\u2060-\u206f\ufeff]/g;
  const visible = (text) => String(text ?? "").replace(HIDDEN,
    (ch) => "⟨U+" + ch.charCodeAt(0).toString(16).toUpperCase().padStart(4, "0") + "⟩");

  function toSvg(x, y) {
    const f = data.frame;
    return [x - f.min_x + f.margin, f.max_y - y + f.margin];
  }

  function positionOf(robot) {
    if (robot.pose) return toSvg(robot.pose.x, robot.pose.y);
    const node = data.nodes[robot.last_beacon];
    return node ? toSvg(node[0], node[1]) : null;
  }

  function marker(robot) {
    let g = document.getElementById("robot-" + robot.id);
    if (g) return g;
    g = document.createElementNS(SVG, "g");
    g.id = "robot-" + robot.id;
    g.dataset.robotId = robot.id;
    g.setAttribute("tabindex", "0");
    g.setAttribute("role", "button");
    const heading = document.createElementNS(SVG, "g");
    heading.setAttribute("class", "heading");
    const arrow = document.createElementNS(SVG, "path");
    const u = (n) => (n * unit).toFixed(3);
    arrow.setAttribute("d", `M ${u(1.9)} 0 L ${u(0.9)} ${u(-0.7)} L ${u(0.9)} ${u(0.7)} Z`);
    heading.append(arrow);
    const circle = document.createElementNS(SVG, "circle");
    circle.setAttribute("r", (unit * 1.1).toFixed(3));
    const label = document.createElementNS(SVG, "text");
    label.setAttribute("class", "robot-label");
    label.setAttribute("y", (unit * 0.35).toFixed(3));
    label.setAttribute("text-anchor", "middle");
    label.textContent = visible(robot.name).slice(0, 3);
    const title = document.createElementNS(SVG, "title");
    title.textContent = visible(robot.name);
    g.append(heading, circle, label, title);
    layer.append(g);
    listen(g);
    return g;
  }

  function place(robot) {
    const g = marker(robot);
    const where = positionOf(robot);
    g.toggleAttribute("hidden", where === null);
    if (where) g.setAttribute("transform", `translate(${where[0].toFixed(2)},${where[1].toFixed(2)})`);
    const heading = g.querySelector(".heading");
    heading.toggleAttribute("hidden", !robot.pose);  // the map's y is up, the SVG's down
    if (robot.pose) heading.setAttribute("transform", `rotate(${(-robot.pose.yaw * 180 / Math.PI).toFixed(1)})`);
    g.setAttribute("class", `robot state-${robot.state}${selected === robot.id ? " selected" : ""}`);
    g.dataset.beacon = robot.last_beacon || "";
    g.setAttribute("aria-label", `Robot ${visible(robot.name)}: ${robot.state}` +
      (robot.last_beacon ? `, at ${visible(robot.last_beacon)}` : ""));
    const badge = document.querySelector(`[data-robot-state="${robot.id}"]`);
    if (badge) { badge.textContent = robot.state; badge.className = `state state-${robot.state}`; }
  }

  function currentLeg(robot) {
    const trip = robot.trip_id ? trips.get(String(robot.trip_id)) : null;
    return trip ? trip.legs.find((leg) => leg.status !== "done") || null : null;
  }

  function routeAhead(robot, leg) {  // the rest of the leg's route, from the robot's beacon on
    const route = leg && leg.route ? leg.route : [];
    const here = route.indexOf(robot.last_beacon);
    return here > 0 ? route.slice(here) : route;
  }

  function drawRoute(robot) {
    const leg = robot ? currentLeg(robot) : null;
    const points = (robot ? routeAhead(robot, leg) : [])
      .map((name) => data.nodes[name]).filter(Boolean)
      .map(([x, y]) => toSvg(x, y).map((v) => v.toFixed(2)).join(","));
    routeLine.setAttribute("points", points.join(" "));
  }

  function row(term, value) {
    const dt = document.createElement("dt"), dd = document.createElement("dd");
    dt.textContent = term;
    dd.textContent = value;
    return [dt, dd];
  }

  function describe(robot) {
    if (!robot) { detail.textContent = "Select a robot on the map, or in the list, to see its state and route."; return; }
    const leg = currentLeg(robot);
    const dl = document.createElement("dl");
    dl.className = "facts";
    dl.append(...row("Robot", visible(robot.name)), ...row("State", robot.state),
      ...row("Layer", visible(robot.layer || "—")),
      ...row("Battery", robot.battery == null ? "—" : Math.round(robot.battery * 100) + " %"),
      ...row("Last beacon", visible(robot.last_beacon || "—") + (robot.docked ? " (docked)" : "")),
      ...row("Leg", leg ? `${leg.kind} to ${visible(leg.to)} (${leg.status})` : "none"),
      ...row("Route ahead", leg && leg.route ? routeAhead(robot, leg).map(visible).join(" → ") : "—"));
    const link = document.createElement("a");
    link.href = "/fleet/" + robot.id;
    link.textContent = "Robot's page";
    detail.replaceChildren(dl, link);
    detail.className = "";
  }

  function show(id) { const r = robots.get(id) || null; describe(r); drawRoute(r); }

  function select(id) {
    const before = selected;
    selected = id;
    for (const rid of [before, id]) if (rid !== null && robots.has(rid)) place(robots.get(rid));
    show(id);
  }

  function listen(g) {
    const id = Number(g.dataset.robotId);
    g.addEventListener("click", () => select(id));
    g.addEventListener("keydown", (e) => {
      if (e.key === "Enter" || e.key === " ") { e.preventDefault(); select(id); }
    });
    g.addEventListener("mouseenter", () => show(id));
    g.addEventListener("mouseleave", () => show(selected));
  }

  document.querySelectorAll("#robots .robot").forEach(listen);
  document.querySelectorAll("[data-select-robot]").forEach((b) =>
    b.addEventListener("click", () => select(Number(b.dataset.selectRobot))));

  function connect() {
    const stream = new EventSource("/api/v1/stream?types=robot,trip");
    stream.addEventListener("hello", () => {
      document.body.dataset.live = "on";
      liveState.textContent = "Live: following the fleet";
      liveState.className = "live-state on";
    });
    stream.addEventListener("robot", (e) => {
      const robot = JSON.parse(e.data);
      robots.set(robot.id, robot);
      place(robot);
      if (robot.id === selected) show(selected);
    });
    stream.addEventListener("trip", (e) => {
      const trip = JSON.parse(e.data);
      trips.set(String(trip.id), trip);
      if (selected !== null) show(selected);
    });
    stream.onerror = () => {
      liveState.textContent = "Live updates interrupted; reconnecting…";
      liveState.className = "live-state";
    };
  }

  function revealTunnel() {  // a tunnel picked on the map: its entry in the list, opened
    if (!/^#tunnel-\d+$/.test(location.hash)) return;
    document.getElementById("all-tunnels").open = true;
    document.querySelector(location.hash).scrollIntoView({ block: "center" });
  }
  window.addEventListener("hashchange", revealTunnel);
  revealTunnel();

  const hash = location.hash.match(/^#robot-(\d+)$/);
  if (hash) select(Number(hash[1]));
  connect();
})();
