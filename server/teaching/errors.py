"""The service's own refusal: input it cannot use (the app turns it into a 422 with this
message)."""


class BadRequest(ValueError):
    """Input the service refuses (a 422 with this message)."""
