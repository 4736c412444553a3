// The page's colours, from colours.json (the one place they are defined; the 3D scene reads the
// same file). `applyColours()` also publishes them as CSS variables for style.css.

const data = await (await fetch(new URL("colours.json", import.meta.url))).json();

export const CUBE_FILL = data.cubes;
export const MEANING_COLOURS = data.meanings;
export const PLOT_COLOURS = data.plot;
export const SCENE_COLOURS = data.scene;

/** Sets --accent, --green, ... and --meaning-<name>, --cube-<name> on the document. */
export function applyColours(root = document.documentElement) {
  for (const [name, value] of Object.entries(data.page)) root.style.setProperty(`--${name}`, value);
  for (const [name, value] of Object.entries(data.meanings)) root.style.setProperty(`--meaning-${name}`, value);
  for (const [name, value] of Object.entries(data.cubes)) root.style.setProperty(`--cube-${name}`, value);
  for (const [name, value] of Object.entries(data.plot)) root.style.setProperty(`--plot-${name}`, value);
}
