// The embedded 3D scene: viser's client, served by this server at /scene/ and talking over a
// websocket relayed by it, so it shares the page's scheme (https -> wss) and origin.

import { api, sessionPath } from "./api.js";
import { $, showError } from "./dom.js";

/** The iframe address that shows a session's robot, on the page's own origin. */
export function sceneUrl(info, where = location) {
  const ws = `${where.protocol === "https:" ? "wss" : "ws"}://${where.host}${info.path}`;
  return `${where.origin}${info.page}?websocket=${encodeURIComponent(ws)}`;
}

export async function loadScene(session) {
  const frame = $("scene");
  let info = null;
  try {
    info = await api("POST", sessionPath(session.id, "/scene"));
  } catch (e) {
    showError(`The 3D scene could not be found: ${e.message}`);
  }
  const off = !info || info.port === null;
  frame.hidden = off;
  $("reset-view").hidden = off;
  $("scene-off").hidden = !off;
  if (off) return;
  const url = sceneUrl(info);
  if (frame.dataset.src !== url) {
    frame.dataset.src = url;
    frame.src = url;
  }
}

export async function resetView(session) {
  await api("POST", sessionPath(session.id, "/scene/reset-view"));
}
