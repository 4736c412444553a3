"""The exceptions of `speech`: the server turns them into a 4xx carrying their message."""


class AudioError(ValueError):
    """A recording we cannot turn into a signal. The message is a sentence for the person who
    recorded it: what is wrong, and what to do about it."""


class DatabaseError(ValueError):
    """A speech database or a base-word folder that is missing, empty or malformed. The message
    names the directory."""
