// What the page knows now: the server's config, the open session and its steps, the sessions.

export const app = {
  config: null,
  session: null,
  steps: [],
  sessions: [],
  busy: false,
};

export const CONFIDENT = 0.9;

export function nameOf(id) {
  const found = app.sessions.find((x) => x.id === id);
  return found ? found.name : id;
}
