"""`parlance users` (server/cli/users.py): accounts made on the server's computer, the password
read from stdin when it is not a terminal, and an API token that signs a script in."""

from __future__ import annotations

import io
import warnings

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from parlance.server.cli.main import main
from parlance.server.http.app import create_app
from parlance.server.settings import Settings
from parlance.sessions import SessionStore
from tests.server.conftest import BASE_URL


def test_users_add_reads_the_password_from_stdin_and_the_account_signs_in(
        tmp_path, monkeypatch, capsys):
    data = tmp_path / "data"
    monkeypatch.setattr("sys.stdin", io.StringIO("a long password\n"))
    assert main(["users", "add", "ada", "--role", "researcher", "--data-dir", str(data)]) == 0
    assert "researcher account 'ada'" in capsys.readouterr().out
    with SessionStore(data) as store:
        assert store.accounts.check_password("ada", "a long password").role == "researcher"
    monkeypatch.setattr("sys.stdin", io.StringIO("short\n"))
    assert main(["users", "add", "bob", "--data-dir", str(data)]) == 1
    assert "at least 8" in capsys.readouterr().err
    monkeypatch.setattr("sys.stdin", io.StringIO("a long password\n"))
    assert main(["users", "add", "ada", "--data-dir", str(data)]) == 1
    assert "already an account" in capsys.readouterr().err
    assert main(["users", "list", "--data-dir", str(data)]) == 0
    assert capsys.readouterr().out == "ada\tresearcher\n"


def test_users_token_prints_a_bearer_token_for_a_script(tmp_path, capsys, monkeypatch):
    data = tmp_path / "data"
    monkeypatch.setattr("sys.stdin", io.StringIO("a long password\n"))
    main(["users", "add", "ada", "--data-dir", str(data)])
    capsys.readouterr()
    assert main(["users", "token", "ada", "--data-dir", str(data)]) == 0
    token = capsys.readouterr().out.strip()
    assert main(["users", "token", "nobody", "--data-dir", str(data)]) == 1
    assert "no account 'nobody'" in capsys.readouterr().err
    app = create_app(Settings(data_dir=data, warm_up=False, host="0.0.0.0"))
    with TestClient(app, base_url=BASE_URL) as client:
        me = client.get("/api/me", headers={"Authorization": f"Bearer {token}"})
        assert me.status_code == 200 and me.json()["name"] == "ada"
