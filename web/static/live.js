// Live updates from /api/v1/stream: the fleet table, a delivery's tracking page, a robot's page.
"use strict";
(function () {
  const fleet = document.querySelector("[data-live-fleet]");
  const tracked = document.querySelector("[data-live-delivery]");
  const robotPage = document.querySelector("[data-live-robot]");
  const listed = document.querySelector("[data-live-deliveries]");
  if (!fleet && !tracked && !robotPage && !listed) return;
  const HIDDEN = /[\u0000-\u001f\u007f-\u009f\u00ad\u061c\u200b-\u200f\u2028-\u202e\u2060-\u206f\ufeff]/g;
  const visible = (text) => String(text ?? "").replace(HIDDEN,
    (ch) => "⟨U+" + ch.charCodeAt(0).toString(16).toUpperCase().padStart(4, "0") + "⟩");

  function updateRow(robot) {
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

  // A robot's page is drawn again from the server (its mind and events are not in the stream),
  // at most once every two seconds.
  let refreshing = null;
  function refreshRobot() {
    if (refreshing) return;
    refreshing = setTimeout(async () => {
      const answer = await fetch(location.pathname, { headers: { Accept: "text/html" } });
      const page = new DOMParser().parseFromString(await answer.text(), "text/html");
      const fresh = page.getElementById("robot-live");
      if (answer.ok && fresh) robotPage.replaceChildren(...fresh.childNodes);
      refreshing = null;
    }, 2000);
  }

  function onRobot(robot) {
    if (fleet) updateRow(robot);
    if (robotPage && String(robot.id) === robotPage.dataset.liveRobot) refreshRobot();
  }

  const unseen = new Set();
  function updateListed(delivery) {
    const badge = listed.querySelector(`tr[data-delivery-id="${delivery.id}"] [data-field="status"]`);
    if (badge) {
      badge.textContent = delivery.status.replaceAll("_", " ");
      badge.className = `status status-${delivery.status}`;
      return;
    }
    unseen.add(delivery.id);
    const notice = document.getElementById("new-deliveries");
    notice.replaceChildren(`${unseen.size} more changed or new; `);
    const link = document.createElement("a");
    link.href = location.pathname + location.search;
    link.textContent = "show them";
    notice.append(link);
    notice.hidden = false;
  }

  function onDelivery(delivery) {
    if (listed) { updateListed(delivery); return; }
    if (String(delivery.id) === tracked.dataset.liveDelivery && delivery.status !== tracked.dataset.status) {
      stream.close();
      location.replace("/deliveries/" + delivery.id);  // the new step, its actions and its robot
    }
  }

  const stream = new EventSource("/api/v1/stream?types=" + (tracked || listed ? "delivery" : "robot"));
  stream.addEventListener("hello", () => { document.body.dataset.live = "on"; });
  document.addEventListener("submit", () => stream.close());  // this page's own form goes on
  if (fleet || robotPage) stream.addEventListener("robot", (e) => onRobot(JSON.parse(e.data)));
  if (tracked || listed) stream.addEventListener("delivery", (e) => onDelivery(JSON.parse(e.data)));
})();
