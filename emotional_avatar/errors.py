"""Errors the core raises. Each carries a message meant for the user, in one line."""


class AvatarError(Exception):
    """Base class: a problem the user can act on (bad input, missing files, ...)."""


class InvalidInputError(AvatarError):
    """An input file or array is unreadable, malformed or inconsistent."""


class MissingAssetError(AvatarError):
    """A file that set-up provides (model, default avatar) is not where it should be."""


class OutputError(AvatarError):
    """An output path cannot be written (missing folder, read-only, a folder, one of the inputs, disk full)."""
