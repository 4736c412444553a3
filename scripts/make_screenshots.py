"""The README's screenshots of the teaching page, at 1280 x 800 and at 390 x 844 (a phone).

A session is taught 12 answers over HTTP (the buttons, for a goal in mind), then opened in
Chromium with its 3D scene:

    .venv/bin/python scripts/make_screenshots.py   # writes docs/teaching-1280x800.png, -390x844.png
"""

from __future__ import annotations

import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import httpx  # noqa: E402

from tests.webui.conftest import BASE_ARGS, CHROMIUM, LiveServer  # noqa: E402
from tests.webui.pages import feedback_word  # noqa: E402

SIZES = ((1280, 800), (390, 844))


def main() -> int:
    from playwright.sync_api import sync_playwright

    tmp = pathlib.Path(tempfile.mkdtemp(prefix="parlance-shots-"))
    with LiveServer(tmp) as server, sync_playwright() as p:
        api = httpx.Client(base_url=server.url, timeout=60)
        s = api.post("/api/sessions", json={"frame": "feedback", "modality": "both", "seed": 4,
                                            "secret_goal": 100, "name": "My first task"}).json()
        for n in range(12):
            button = "correct" if feedback_word(s) == "yes" else "wrong"
            s = api.post(f"/api/sessions/{s['id']}/instructions", data={"step": n, "button": button}).json()
        browser = p.chromium.launch(executable_path=CHROMIUM, args=BASE_ARGS)
        for width, height in SIZES:
            phone = width < 600
            page = browser.new_context(viewport={"width": width, "height": height},
                                       has_touch=phone, is_mobile=phone).new_page()
            page.goto(f"{server.url}/#session={s['id']}")
            page.wait_for_selector("body[data-ready=true]")
            page.frame_locator("#scene").locator("canvas").first.wait_for(timeout=60_000)
            time.sleep(6)  # the scene's first frames (software WebGL)
            out = ROOT / "docs" / f"teaching-{width}x{height}.png"
            page.screenshot(path=str(out))
            print(out.relative_to(ROOT), out.stat().st_size, "bytes")
            page.context.close()
        browser.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
