"""The authorizer: may this account take this action on this session?

Actions: ``read`` (see a session, its steps, recordings, export), ``teach`` (answer, undo,
"show me", rename, reuse its words) and ``delete``. A teacher or participant may do all three
to their own sessions and nothing to anyone else's; a researcher may also read and delete
everyone's (a study's analysis, and deleting a participant's data on request), but teaches
only their own. Studies (listing every session, participant links) are for researchers.

A session the account may not act on is reported exactly as a missing one
(`SessionNotFound`, a 404 with the same message): a refusal never confirms that an id exists.
"""

from __future__ import annotations

from parlance.sessions import SessionRecord, SessionStore, User

ACTIONS = ("read", "teach", "delete")
_RESEARCHER_ANYWHERE = {"read", "delete"}


class Authorizer:
    def scope(self, user: User, action: str) -> int | None:
        """Whose sessions ``user`` may take ``action`` on: their own id, or None (anyone's)."""
        if action not in ACTIONS:
            raise ValueError(f"unknown action {action!r}")
        if user.role == "researcher" and action in _RESEARCHER_ANYWHERE:
            return None
        return user.id

    def session(self, store: SessionStore, user: User, action: str,
                session_id: str) -> SessionRecord:
        """The session if ``user`` may take ``action`` on it; else `SessionNotFound`."""
        return store.get(session_id, owner=self.scope(user, action))

    def may_study(self, user: User) -> bool:
        return user.role == "researcher"


def action_of(method: str) -> str:
    """An HTTP method's action: reading is safe, DELETE deletes, everything else teaches."""
    method = method.upper()
    if method in ("GET", "HEAD", "OPTIONS"):
        return "read"
    return "delete" if method == "DELETE" else "teach"
