"""Subcommands of `parlance` for this package (placeholder until implemented)."""


def register(sub, bench) -> None:
    pass
