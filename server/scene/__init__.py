"""The 3D scene: each session's robot drawn with viser, the pose maths behind it, and the relay
that serves viser's client on the page's own origin. It knows nothing about learning."""
