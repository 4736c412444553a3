"""A whole teaching session hands-free, in a real Chromium with the fake microphone (issue 14).

A simulated teacher with a goal in mind answers every move with a spoken "yes" or "no" (espeak-ng
words played into Chromium's fake microphone, see tests/webui/pages.py::SpokenTeacher); the page
listens by itself after each move. After
one click (hands-free on) there is no key or mouse input. Prints one line per answer (step,
word, the step count the page showed, the robot's belief in the goal) and a summary:

    .venv/bin/python docs/hands_free_session.py [--answers 80] [--goal 100] [--seeds 1 2]
                                                   [--json FILE]

Each session (one per seed) stops once the robot's belief in the taught goal passes 0.9 (after
at least 20 answers). docs/hands-free-run.json was made with `--seeds 1 2 --json` that file.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]

import httpx  # noqa: E402

from tests.webui.conftest import BASE_ARGS, CHROMIUM, FakeMicrophone, LiveServer, say_wav  # noqa: E402
from tests.webui.pages import SpokenTeacher  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--answers", type=int, default=80)
    parser.add_argument("--goal", type=int, default=100)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1])
    parser.add_argument("--json", type=pathlib.Path)
    args = parser.parse_args(argv)
    runs = [run_session(seed, args.answers, args.goal) for seed in args.seeds]
    if args.json:
        args.json.write_text(json.dumps({"runs": runs}, indent=1) + "\n")
    return 0 if all(r["summary"]["each_exactly_one_step"] and r["summary"]["first_answer_over_0.9"]
                    for r in runs) else 1


def run_session(seed: int, answers: int, goal: int) -> dict:
    """One hands-free session in a fresh server and browser; its per-answer rows and summary."""
    from playwright.sync_api import sync_playwright

    tmp = pathlib.Path(tempfile.mkdtemp(prefix="parlance-hands-free-"))
    words = {w: say_wav(w, tmp / f"{w}.wav") for w in ("yes", "no")}
    mic = FakeMicrophone(tmp / "mic.wav")
    rows = []
    with LiveServer(tmp / "data") as server, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=BASE_ARGS + [
            "--use-fake-ui-for-media-stream", "--use-fake-device-for-media-stream",
            f"--use-file-for-fake-audio-capture={mic.path}%noloop"])
        api = httpx.Client(base_url=server.url, timeout=60)
        session = api.post("/api/sessions", json={"frame": "feedback", "modality": "words",
                                                  "seed": seed, "secret_goal": goal}).json()
        page = browser.new_context(viewport={"width": 1280, "height": 800}).new_page()
        page.set_default_timeout(60_000)
        page.on("pageerror", lambda e: print("page error:", e))
        page.goto(f"{server.url}/#session={session['id']}")
        page.wait_for_selector("body[data-ready=true]")
        page.frame_locator("#scene").locator("canvas").first.wait_for(timeout=60_000)
        teacher = SpokenTeacher(page, mic, words)
        teacher.speak_for(session)
        page.get_by_label("Hands-free").check()  # the one input
        t0 = time.time()
        for n in range(answers):
            try:
                page.wait_for_function(
                    f"document.querySelector('[data-testid=step-count]').textContent !== '{n}'"
                    " || !document.getElementById('error').hidden")
            except Exception:  # noqa: BLE001 - say what the page showed, then stop
                print("stalled:", page.evaluate("[document.getElementById('mic-state').textContent,"
                                                " document.body.dataset.listening]"))
                break
            if not page.locator("#error").is_hidden():
                print("error:", page.locator("#error-text").inner_text())
                break
            session = api.get(f"/api/sessions/{session['id']}").json()
            rows.append({"answer": n + 1, "word": teacher.played[n],
                         "page_step": int(page.get_by_test_id("step-count").inner_text()),
                         "server_step": session["step"], "secret_p": session["secret_p"],
                         "seconds": round(time.time() - t0, 1)})
            print(json.dumps(rows[-1]), flush=True)
            if session["secret_p"] > 0.9 and n + 1 >= 20:
                break
        page.get_by_label("Hands-free").uncheck()
        browser.close()
    one_step_each = all(r["page_step"] == r["server_step"] == r["answer"] for r in rows)
    reached = next((r["answer"] for r in rows if r["secret_p"] > 0.9), None)
    summary = {"seed": seed, "answers": len(rows), "each_exactly_one_step": one_step_each,
               "first_answer_over_0.9": reached,
               "final_secret_p": rows[-1]["secret_p"] if rows else None,
               "seconds": rows[-1]["seconds"] if rows else None}
    print(json.dumps(summary))
    return {"summary": summary, "answers": rows}

if __name__ == "__main__":
    raise SystemExit(main())
