"""The failure cases of `sessions`. Each message is a sentence for the person at the page."""


class SessionError(Exception):
    """Base class: something about stored sessions that the caller asked for and cannot have."""


class SessionNotFound(SessionError, LookupError):
    def __init__(self, session_id: str):
        super().__init__(f"There is no session '{session_id}'; it may have been deleted.")
        self.session_id = session_id


class StepNotFound(SessionError, LookupError):
    def __init__(self, session_id: str, n: int):
        super().__init__(f"Session '{session_id}' has no answered step {n}.")
        self.session_id, self.n = session_id, n


class NoRecording(SessionError, LookupError):
    def __init__(self, session_id: str, n: int):
        super().__init__(f"Step {n} of session '{session_id}' was answered without a recording.")
        self.session_id, self.n = session_id, n


class ModelNotFound(SessionError, LookupError):
    def __init__(self, model_id: int):
        super().__init__(f"There is no saved instruction model {model_id}.")
        self.model_id = model_id


class StepConflict(SessionError):
    """The answer is not for the step the session waits for (stale page, or a second answer)."""

    def __init__(self, session_id: str, expected: int, given: int):
        if given < expected:
            detail = (f"step {given} was already answered; the robot now waits for an answer "
                      f"to step {expected}. Reload the session and answer the current step.")
        else:
            detail = (f"the robot waits for an answer to step {expected}, not step {given}.")
        super().__init__(f"Session '{session_id}': {detail}")
        self.session_id, self.expected, self.given = session_id, expected, given


class StoreUnusable(SessionError):
    """The sessions file cannot be used as it is (damaged, not writable, disk full); the
    message names the path and what to do."""


class NothingToUndo(SessionError, ValueError):
    def __init__(self, session_id: str):
        super().__init__(f"Session '{session_id}' has no answer yet: there is nothing to undo.")
        self.session_id = session_id


class ArchiveError(SessionError, ValueError):
    """An uploaded session archive that is not a zip we wrote, or is damaged."""


class AccountError(SessionError, ValueError):
    """An account that cannot be made or changed as asked (a name taken, an unknown role)."""


class UnknownAccount(SessionError, LookupError):
    def __init__(self, name: str):
        super().__init__(f"There is no account '{name}'.")
        self.name = name


class LinkNotFound(SessionError, LookupError):
    def __init__(self, link_id: int):
        super().__init__(f"There is no participant link {link_id}.")
        self.link_id = link_id
