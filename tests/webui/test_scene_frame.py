"""webui/scene-frame.js and server/scene/relay.py: the embedded scene is served on the page's own
origin (so https gives wss and postMessage stays in one origin), viser's developer panel is not
shown over it, and "Reset view" puts the camera back."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from parlance.server.scene.pose import CAMERA_POSITION
from tests.webui.pages import start_session

pytestmark = pytest.mark.browser

URL_OF = """async (where) => {
  const { sceneUrl } = await import('/scene-frame.js');
  return sceneUrl({ page: '/scene/', path: '/scene/session/abc' }, where);
}"""


def test_the_scene_address_follows_the_pages_scheme_and_host(browser_without_mic, open_page):
    page, _ = open_page(browser_without_mic, scene=False)
    https = page.evaluate(URL_OF, {"protocol": "https:", "host": "teach.example:8443",
                                   "origin": "https://teach.example:8443"})
    assert https == ("https://teach.example:8443/scene/?websocket="
                     "wss%3A%2F%2Fteach.example%3A8443%2Fscene%2Fsession%2Fabc")
    http = page.evaluate(URL_OF, {"protocol": "http:", "host": "[::1]:8000", "origin": "http://[::1]:8000"})
    assert http.startswith("http://[::1]:8000/scene/?websocket=ws%3A%2F%2F%5B%3A%3A1%5D%3A8000")


def test_the_embedded_scene_hides_visers_panel_and_reset_view_puts_the_camera_back(
    live_server, browser_with_mic, open_page
):
    page, log = open_page(browser_with_mic)
    messages = []
    page.on("console", lambda m: messages.append(m.text))
    session_id = start_session(page, modality="buttons")
    frame = page.frame(url=re.compile(r"/scene/\?websocket="))
    assert frame.url.startswith(live_server.url + "/scene/")  # the page's own origin
    for text in ("Save Canvas", "Dev Settings", "Connected"):
        assert frame.get_by_text(text).count() == 0 or not frame.get_by_text(text).first.is_visible(), text

    session = live_server.scene._sessions[session_id]
    (view,) = session.clients.values()
    view.client.camera.position = (0.2, 0.9, 0.3)  # as if the person had dragged the view away
    deadline = time.time() + 10
    while np.allclose(view.client.camera.position, CAMERA_POSITION, atol=1e-3) and time.time() < deadline:
        time.sleep(0.05)
    page.get_by_role("button", name="Reset view").click()
    deadline = time.time() + 10
    while not np.allclose(view.client.camera.position, CAMERA_POSITION, atol=1e-3) and time.time() < deadline:
        time.sleep(0.05)
    assert np.allclose(view.client.camera.position, CAMERA_POSITION, atol=1e-3)
    assert not [m for m in messages if "postMessage" in m]
    assert log.errors == []


def test_over_https_the_scene_comes_over_https_and_wss_from_the_same_server(
    playwright_instance, tmp_path
):
    import shutil
    import subprocess

    from tests.webui.conftest import BASE_ARGS, CHROMIUM, LiveServer

    if shutil.which("openssl") is None:
        pytest.skip("openssl is needed to make a test certificate")
    key, cert = tmp_path / "key.pem", tmp_path / "cert.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-subj", "/CN=127.0.0.1", "-keyout", str(key), "-out", str(cert)],
                   check=True, capture_output=True)
    browser = playwright_instance.chromium.launch(
        executable_path=CHROMIUM, args=BASE_ARGS + ["--ignore-certificate-errors"])
    with LiveServer(tmp_path / "data", tls=(key, cert)) as server:
        import httpx

        session = httpx.post(f"{server.url}/api/sessions", verify=False, headers=server.headers,
                             json={"frame": "feedback", "modality": "buttons"}).json()
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        sockets, insecure = [], []
        page.on("websocket", lambda ws: sockets.append(ws.url))
        page.on("request", lambda r: r.url.startswith(("http:", "ws:")) and insecure.append(r.url))
        page.goto(server.signed_in_url(f"/#session={session['id']}"))
        page.wait_for_selector("body[data-ready=true]", timeout=30_000)
        deadline = time.time() + 60
        while server.scene.viewers(session["id"]) < 1 and time.time() < deadline:
            time.sleep(0.1)
        assert server.scene.viewers(session["id"]) == 1, "the scene did not connect over wss"
        assert page.locator("#scene").get_attribute("src").startswith(server.url + "/scene/?")
        assert sockets and all(url.startswith("wss://127.0.0.1") for url in sockets), sockets
        assert insecure == []
    browser.close()
