"""The browser boundary in a real Chromium (server/http/boundary.py): the page and the scene work
under their CSP with no violation, and another site's page can neither post into a session
(CSRF), nor read the API, nor frame the page."""

from __future__ import annotations

import time

import httpx
import pytest

from tests.webui.pages import start_session, wait_step

pytestmark = pytest.mark.browser

WATCH_CSP = """
window.__csp = [];
document.addEventListener("securitypolicyviolation",
  (e) => window.__csp.push(`${e.violatedDirective} ${e.blockedURI} ${location.pathname} ${e.sample} ${e.sourceFile}:${e.lineNumber}`));
"""


def test_the_page_and_the_scene_work_under_their_csp_without_a_violation(
        live_server, browser_with_mic, open_page):
    page, log = open_page(browser_with_mic, init_script=WATCH_CSP)
    session_id = start_session(page)  # waits until the scene has drawn
    deadline = time.time() + 30
    while live_server.scene.viewers(session_id) < 1 and time.time() < deadline:
        time.sleep(0.1)
    assert live_server.scene.viewers(session_id) == 1
    page.get_by_role("button", name="Correct").click()
    wait_step(page, 1)
    scene = next(f for f in page.frames if "/scene/" in f.url)
    violations = page.evaluate("window.__csp") + scene.evaluate("window.__csp")
    assert violations == [] and log.errors == []
    for path in ("/", "/scene/"):
        csp = httpx.get(live_server.url + path).headers["content-security-policy"]
        assert "frame-ancestors 'self'" in csp


EVIL_PAGE = """<!doctype html><html><body>
<form id="f" method="post" enctype="multipart/form-data" action="{target}">
  <input name="step" value="{step}"><input name="button" value="correct"></form>
<iframe id="framed" src="{base}/"></iframe>
<script>
window.results = {{}};
fetch("{base}/api/sessions", {{credentials: "include"}})
  .then(r => r.text()).then(t => window.results.read = t, e => window.results.read = "refused: " + e);
fetch("{target}", {{method: "POST", mode: "no-cors", body: (() => {{
  const d = new FormData(); d.append("step", "{step}"); d.append("button", "wrong"); return d; }})()}})
  .then(() => window.results.posted = true, () => window.results.posted = true);
</script></body></html>"""


def test_another_sites_page_cannot_post_into_read_or_frame_a_session(
        live_server, browser_without_mic, tmp_path):
    base = live_server.url
    session = httpx.post(f"{base}/api/sessions",
                         json={"frame": "feedback", "modality": "both", "seed": 4}).json()
    target = f"{base}/api/sessions/{session['id']}/instructions"
    context = browser_without_mic.new_context()
    context.route("http://evil.example/**", lambda route: route.fulfill(
        content_type="text/html",
        body=EVIL_PAGE.format(base=base, target=target, step=session["step"])))
    page = context.new_page()
    refused = []
    page.on("response", lambda r: refused.append(r.status) if r.url == target else None)
    try:
        page.goto("http://evil.example/")
        page.wait_for_function("() => window.results.posted && window.results.read !== undefined")
        assert page.evaluate("window.results.read").startswith("refused")  # CORS closed
        with page.expect_navigation():
            page.evaluate("document.getElementById('f').submit()")  # a plain form post
        assert "cross-site request forgery" in page.content()
        framed = page.frame_locator("#framed").locator("body[data-ready=true]")
        assert framed.count() == 0  # frame-ancestors 'self': the page is not drawn in the frame
    finally:
        context.close()
    assert refused and set(refused) == {403}
    after = httpx.get(f"{base}/api/sessions/{session['id']}").json()
    assert after["step"] == session["step"]
    assert httpx.get(f"{base}/api/sessions/{session['id']}/steps").json() == []
