"""The refusals of `server.auth`, each a sentence for the person (app.py maps them to HTTP)."""


class NotSignedIn(Exception):
    """401: no credentials, or ones that sign no one in (unknown, revoked, expired)."""

    def __init__(self, detail: str = "Sign in first: this server needs to know who you are "
                 "(open the link `parlance serve` printed, sign in with your name and password, "
                 "or send 'Authorization: Bearer TOKEN'; see /docs)."):
        super().__init__(detail)


class WrongCredentials(NotSignedIn):
    def __init__(self, what: str = "name or password"):
        super().__init__(f"Wrong {what}; nothing was signed in. Check it and try again.")


class Forbidden(Exception):
    """403: an action of a role this account does not have (never about a resource's id)."""
