// Live updates of the fleet table and a delivery's tracking page, from /api/v1/stream.
"use strict";
(function () {
  const fleet = document.querySelector("[data-live-fleet]");
  const tracked = document.querySelector("[data-live-delivery]");
  if (!fleet && !tracked) return;
  const HIDDEN = /[\u0000-\u001f\u007f-\u009f\u00ad\u061c\u200b-\u200f\u2028-\u202e\u2060-\u206f\ufeff]/g;
  const visible = (text) => String(text ?? "").replace(HIDDEN,
    (ch) => "⟨U+" + ch.charCodeAt(0).toString(16).toUpperCase().padStart(4, "0") + "⟩");

  function updateRobot(robot) {
    const tr = fleet.querySelector(`tr[data-robot-id="${robot.id}"]`);
    if (!tr) return;
    const set = (field, text) => { const td = tr.querySelector(`[data-field="${field}"]`); if (td) td.textContent = text; };
    const state = tr.querySelector('[data-field="state"]');
    state.textContent = robot.state;
    state.className = `state state-${robot.state}`;
    set("layer", visible(robot.layer || "—"));
    set("battery", robot.battery == null ? "—" : Math.round(robot.battery * 100) + " %");
    set("last_beacon", visible(robot.last_beacon || "—") + (robot.docked ? " (docked)" : ""));
    if (robot.last_seen_at) set("last_seen_at", robot.last_seen_at.slice(11, 19) + " UTC");
  }

  const types = fleet ? "robot" : "delivery";
  const stream = new EventSource("/api/v1/stream?types=" + types);
  stream.addEventListener("hello", () => { document.body.dataset.live = "on"; });
  document.addEventListener("submit", () => stream.close());  // this page's own form goes on
  if (fleet) stream.addEventListener("robot", (e) => updateRobot(JSON.parse(e.data)));
  if (tracked) stream.addEventListener("delivery", (e) => {
    const delivery = JSON.parse(e.data);
    if (String(delivery.id) === tracked.dataset.liveDelivery && delivery.status !== tracked.dataset.status) {
      stream.close();
      location.replace("/deliveries/" + delivery.id);  // the new step, its actions and its robot
    }
  });
})();
