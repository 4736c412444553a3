"""The teaching page: static HTML, CSS and JS served by the server. No build step, no CDN."""
