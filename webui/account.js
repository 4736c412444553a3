// Who is signed in: trade the token of the address (the URL `parlance serve` printed, or a
// participant link) for the sign-in cookie and drop it from the address bar, or show the
// sign-in form; then the account line (sign out, delete all my data).

import { api } from "./api.js";
import { $, guarded, say } from "./dom.js";
import { app } from "./state.js";

/** Resolves with the signed-in account (/api/me), once there is one. */
export async function signIn(config) {
  const params = new URLSearchParams(location.search);
  const token = params.get("token");
  if (token) {
    params.delete("token"); // out of the address bar, the history and any bookmark
    const rest = params.toString();
    history.replaceState(null, "", location.pathname + (rest ? `?${rest}` : "") + location.hash);
    await guarded(() => api("POST", "/api/auth/link", { token }));
  }
  try {
    return showAccount(await api("GET", "/api/me"));
  } catch (e) {
    if (e.status !== 401) throw e;
  }
  return new Promise((resolve) => showSignIn(config, (me) => resolve(showAccount(me))));
}

function showSignIn(config, done) {
  const auth = config.auth || {};
  $("open-sessions").hidden = true;
  $("sign-in").hidden = false;
  $("sign-in-help").textContent = auth.loopback
    ? "Open the address `parlance serve` printed (it ends in ?token=…) to sign in as the owner of this server, or sign in with an account."
    : "This server needs an account. Ask its owner for one (`parlance users add NAME`)" + (auth.sign_up ? ", or make one here." : ".");
  $("sign-up").hidden = !auth.sign_up;
  const form = $("sign-in-form");
  const submit = (path) => guarded(async () => {
    const data = new FormData(form);
    const me = await api("POST", path, { name: data.get("name"), password: data.get("password") });
    form.reset();
    $("sign-in").hidden = true;
    $("open-sessions").hidden = false;
    done(me);
  });
  form.onsubmit = (e) => { e.preventDefault(); submit("/api/auth/sign-in"); };
  $("sign-up").onclick = () => { if (form.reportValidity()) submit("/api/auth/sign-up"); };
  form.querySelector("input[name=name]").focus();
}

function showAccount(me) {
  app.me = me;
  $("account-name").textContent = `Signed in as ${me.name}${me.role === "teacher" ? "" : ` (${me.role})`}`;
  $("account").hidden = false;
  $("no-recordings").hidden = me.recordings_kept;
  return me;
}

/** The account line's buttons; `onDeleted` after "delete all my data". */
export function setUpAccount({ onDeleted }) {
  $("sign-out").addEventListener("click", () => guarded(async () => {
    await api("POST", "/api/auth/sign-out");
    location.replace(location.pathname);
  }));
  $("delete-my-data").addEventListener("click", () => guarded(async () => {
    if (!confirm("Delete ALL your sessions, their recordings and the words learnt from them? This cannot be undone.")) return;
    const deleted = await api("DELETE", "/api/me/data");
    await onDeleted();
    say(`Deleted ${deleted.sessions.length} session${deleted.sessions.length === 1 ? "" : "s"} and their recordings.`);
  }));
  window.addEventListener("parlance:signed-out", () => {
    if (!$("sign-in").hidden) return;
    $("account").hidden = true;
    showSignIn(app.config, () => location.reload());
  });
}
