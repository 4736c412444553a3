"""`parlance users`: the accounts of a data dir, managed on the server's own computer (whoever
can run this can read the data dir anyway). Passwords are read from a prompt, or from the
first line of stdin when it is not a terminal (``echo "$PW" | parlance users add ada``)."""

from __future__ import annotations

import argparse
import getpass
import pathlib
import sys


def register(sub) -> None:
    users = sub.add_parser("users", help="accounts: add, list, set a password, make an API token",
                           description="The accounts of a Parlance data dir (who may sign in).")
    verbs = users.add_subparsers(dest="verb", required=True, metavar="VERB")

    def data_dir(p):
        p.add_argument("--data-dir", type=pathlib.Path, default=pathlib.Path("parlance-data"),
                       help="the data dir of `parlance serve` (default: ./parlance-data)")
        return p

    add = data_dir(verbs.add_parser("add", help="make an account (asks for its password)"))
    add.add_argument("name")
    add.add_argument("--role", choices=("teacher", "researcher"), default="teacher",
                     help="researcher: also reads and exports every session and makes "
                     "participant links (default: teacher)")
    add.set_defaults(func=add_command)
    data_dir(verbs.add_parser("list", help="the accounts and their roles")).set_defaults(
        func=list_command)
    pw = data_dir(verbs.add_parser("passwd", help="set an account's password"))
    pw.add_argument("name")
    pw.set_defaults(func=passwd_command)
    token = data_dir(verbs.add_parser(
        "token", help="print an API token for a script (Authorization: Bearer TOKEN)"))
    token.add_argument("name")
    token.add_argument("--days", type=float, default=365, help="how long it works (default: 365)")
    token.set_defaults(func=token_command)


def _store(args):
    from parlance.sessions import SessionStore

    return SessionStore(args.data_dir).open()


def _password(confirm: bool = True) -> str:
    if not sys.stdin.isatty():
        return sys.stdin.readline().rstrip("\r\n")
    first = getpass.getpass("Password: ")
    if confirm and getpass.getpass("The same password again: ") != first:
        raise ValueError("The two passwords differ; nothing was changed.")
    return first


def _run(action) -> int:
    from parlance.sessions import SessionError

    try:
        action()
    except (SessionError, ValueError) as exc:
        print(f"parlance users: {exc}", file=sys.stderr)
        return 1
    return 0


def add_command(args: argparse.Namespace) -> int:
    def add():
        password = _password()
        with _store(args) as store:
            first = store.accounts.list() == []
            user = store.accounts.add(args.name, args.role, password)
            print(f"Made the {user.role} account '{user.name}'."
                  + (" It is the first account: the sessions already in "
                     f"{args.data_dir} are now its own." if first else ""))

    return _run(add)


def list_command(args: argparse.Namespace) -> int:
    def show():
        with _store(args) as store:
            for user in store.accounts.list():
                print(f"{user.name}\t{user.role}" + ("" if user.has_password else
                                                     "\t(no password: signs in by link)"))

    return _run(show)


def passwd_command(args: argparse.Namespace) -> int:
    def change():
        password = _password()
        with _store(args) as store:
            store.accounts.set_password(args.name, password)
        print(f"Changed the password of '{args.name}'.")

    return _run(change)


def token_command(args: argparse.Namespace) -> int:
    def make():
        with _store(args) as store:
            user = store.accounts.by_name(args.name)
            print(store.accounts.issue(user.id, "api", lifetime=args.days * 86400,
                                       label="parlance users token"))

    return _run(make)
