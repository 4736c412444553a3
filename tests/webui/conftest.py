"""Fixtures for the page tests: a real server (FastAPI + viser in one process, as `parlance
serve` runs them) and Debian's chromium driven by playwright, with a fake microphone that plays
a WAV file the test chooses. Every page opens signed in, through the token in its address as
the URL `parlance serve` prints it."""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

BASE_ARGS = [
    "--no-sandbox",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-features=MediaRouter,OptimizationHints,Translate",
]


def pytest_collection_modifyitems(config, items):
    if CHROMIUM is None:
        skip = pytest.mark.skip(reason="chromium is not installed (apt-get install chromium)")
        for item in items:
            if "browser" in item.keywords:
                item.add_marker(skip)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LiveServer:
    """`create_app` served by uvicorn in a thread, the 3D scene enabled."""

    def __init__(self, data_dir: Path, tls: tuple[Path, Path] | None = None) -> None:
        """``tls``: (key, certificate) to serve over https, as `serve --ssl-*` does."""
        import uvicorn

        from parlance.server.http.app import create_app
        from parlance.server.settings import Settings

        self.port = _free_port()
        self.scheme = "https" if tls else "http"
        self.app = create_app(Settings(data_dir=data_dir, scene=True, viser_port=_free_port(),
                                       warm_up=True))
        key, cert = tls or (None, None)
        self.server = uvicorn.Server(uvicorn.Config(
            self.app, host="127.0.0.1", port=self.port, log_level="warning", lifespan="on",
            ssl_keyfile=key and str(key), ssl_certfile=cert and str(cert)))
        self.thread = threading.Thread(target=self.server.run, daemon=True)

    @property
    def url(self) -> str:
        return f"{self.scheme}://127.0.0.1:{self.port}"

    @property
    def scene(self):
        return self.app.state.scene

    @property
    def token(self) -> str:
        """The token of the URL `parlance serve` would print (signs in the server's owner)."""
        return self.app.state.identity.url_token

    @property
    def headers(self) -> dict[str, str]:
        """For the tests' own API calls: the owner's token as a Bearer token."""
        return {"Authorization": f"Bearer {self.token}"}

    def signed_in_url(self, path: str = "/") -> str:
        """``path`` opened as the printed URL is: with ``?token=`` (the page trades it for the
        sign-in cookie and drops it from the address)."""
        base, _, fragment = path.partition("#")
        joiner = "&" if "?" in base else "?"
        return f"{self.url}{base}{joiner}token={self.token}" + (f"#{fragment}" if fragment else "")

    def __enter__(self) -> "LiveServer":
        self.thread.start()
        deadline = time.time() + 120
        while not self.server.started:
            if not self.thread.is_alive() or time.time() > deadline:
                raise RuntimeError("the test server did not start")
            time.sleep(0.05)
        return self

    def __exit__(self, *exc) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=20)


@pytest.fixture(scope="session")
def live_server(tmp_path_factory):
    with LiveServer(tmp_path_factory.mktemp("parlance-data")) as server:
        yield server


def say_wav(word: str, path: Path, voice: str = "en") -> Path:
    """A 16 kHz mono WAV of ``word`` (espeak-ng, then sox), with silence around it."""
    raw = path.with_suffix(".raw.wav")
    subprocess.run(["espeak-ng", "-v", voice, "-s", "140", "-w", str(raw), word], check=True)
    subprocess.run(["sox", str(raw), "-r", "16000", "-c", "1", "-b", "16", str(path),
                    "pad", "0.15", "0.4"], check=True)
    raw.unlink()
    return path


@pytest.fixture(scope="session")
def words(tmp_path_factory):
    """Two different spoken words (and a long silence) as WAV files."""
    if shutil.which("espeak-ng") is None or shutil.which("sox") is None:
        pytest.skip("espeak-ng and sox are needed to make the test words")
    d = tmp_path_factory.mktemp("words")
    return {w: say_wav(w, d / f"{w}.wav") for w in ("yes", "no")}


@pytest.fixture(scope="session")
def playwright_instance():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        yield p


class FakeMicrophone:
    """The WAV file chromium's fake microphone plays (from its start) each time the page opens
    the microphone; :meth:`play` chooses the next one."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def play(self, wav: Path) -> None:
        """Atomically: chromium never opens a half-copied file."""
        part = self.path.with_suffix(".part")
        shutil.copyfile(wav, part)
        os.replace(part, self.path)


@pytest.fixture(scope="session")
def microphone(tmp_path_factory, words):
    mic = FakeMicrophone(tmp_path_factory.mktemp("mic") / "mic.wav")
    mic.play(words["yes"])
    return mic


@pytest.fixture(scope="session")
def browser_with_mic(playwright_instance, microphone):
    browser = playwright_instance.chromium.launch(
        executable_path=CHROMIUM,
        args=BASE_ARGS + [
            "--use-fake-ui-for-media-stream",
            "--use-fake-device-for-media-stream",
            f"--use-file-for-fake-audio-capture={microphone.path}%noloop",
            "--autoplay-policy=no-user-gesture-required",
        ],
    )
    yield browser
    browser.close()


@pytest.fixture(scope="session")
def browser_without_mic(playwright_instance):
    """The microphone permission is refused (as when a person clicks "Block")."""
    browser = playwright_instance.chromium.launch(
        executable_path=CHROMIUM,
        args=BASE_ARGS + ["--use-fake-device-for-media-stream", "--deny-permission-prompts"],
    )
    yield browser
    browser.close()


class PageLog:
    """Everything a page asked for and every error it showed or threw."""

    def __init__(self, page) -> None:
        self.requests: list[str] = []
        self.errors: list[str] = []
        page.on("request", lambda r: self.requests.append(r.url))
        page.on("pageerror", lambda e: self.errors.append(str(e)))


@pytest.fixture
def open_page(live_server):
    pages = []

    def _open(browser, path: str = "/", viewport=(1280, 800), touch: bool = False, init_script=None,
              scene: bool = True):
        """A new tab at ``path``; ``touch`` makes it a phone (touch events, mobile viewport);
        ``scene=False`` leaves the 3D scene's frame empty (software WebGL is the slow part)."""
        context = browser.new_context(viewport={"width": viewport[0], "height": viewport[1]},
                                      has_touch=touch, is_mobile=touch)
        if init_script:
            context.add_init_script(init_script)
        if not scene:
            context.route(re.compile(r"/scene/\?"), lambda route: route.fulfill(
                body="<!doctype html><html lang=en><title>3D scene</title></html>",
                content_type="text/html"))
        context.set_default_timeout(60_000)  # generous: CI machines with 2 cores share them
        page = context.new_page()
        log = PageLog(page)
        page.goto(live_server.signed_in_url(path))  # signed in as the printed URL signs in
        page.wait_for_selector("body[data-ready=true]", timeout=30_000)
        pages.append(context)
        return page, log

    yield _open
    for context in pages:
        context.close()


def read_wav(data: bytes) -> tuple[np.ndarray, int]:
    import io

    import soundfile

    x, rate = soundfile.read(io.BytesIO(data), dtype="float32")
    return (x if x.ndim == 1 else x.mean(axis=1)), rate


def similarity(a: np.ndarray, b: np.ndarray) -> float:
    """Peak normalised cross-correlation of two signals at the same rate (1 = same shape)."""
    n = len(a) + len(b)
    size = 1 << (n - 1).bit_length()
    corr = np.fft.irfft(np.fft.rfft(a, size) * np.conj(np.fft.rfft(b, size)), size)
    return float(np.abs(corr).max() / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-12))
