"""Exceptions of the radiosity package.

Every error carries the message the command-line program prints: for a scene, the file, line
and column, what is wrong and a hint (``str(e)``), and the same parts as attributes.
"""

from __future__ import annotations

from typing import Optional, Tuple


class RadiosityError(Exception):
    """Base class of the errors raised by the radiosity package."""

    message: str
    hint: Optional[str]


class SceneError(RadiosityError, ValueError):
    """A scene (file, text or one built in Python) is invalid.

    Attributes: ``file`` (the file name, or ``<scene>`` for a scene built or changed in Python,
    whose text is ``source_text`` and ``Scene.to_toml()``), ``line`` and ``column`` (1-based;
    0 when the error concerns the whole file), ``span`` (byte range in ``source_text``),
    ``message`` and ``hint``.
    """

    file: str
    line: int
    column: int
    span: Optional[Tuple[int, int]]
    source_text: Optional[str]


class ObjectError(RadiosityError, ValueError):
    """An object could not be turned into surfaces or elements (``object`` names it)."""

    object: str


class SolverError(RadiosityError, RuntimeError):
    """The solver refused (for example the direct solver beyond its memory budget) or failed."""


class FileError(RadiosityError, OSError):
    """A file could not be read or written, or is not what it should be.

    Attributes: ``filename`` (the file), ``message`` (what is wrong), and, when the system
    refused (a missing file, no permission), ``errno`` and ``strerror`` as for any ``OSError``
    (else ``None``). ``str(e)`` is the whole message: the file, what is wrong, the system's words.
    """

    def __init__(
        self,
        text: str,
        errno: Optional[int] = None,
        strerror: Optional[str] = None,
        filename: Optional[str] = None,
    ) -> None:
        if errno is None:
            super().__init__(text)
        else:
            super().__init__(errno, strerror if strerror is not None else text)
        self.filename = filename
        self._text = text

    def __str__(self) -> str:
        return self._text


class InvalidArgument(RadiosityError, ValueError):
    """An argument is out of range or of the wrong kind."""


class Cancelled(RadiosityError):
    """The computation was stopped before it finished."""


class RadiosityWarning(UserWarning):
    """A note from the engine about a choice it made."""


__all__ = [
    "RadiosityError",
    "SceneError",
    "ObjectError",
    "SolverError",
    "FileError",
    "InvalidArgument",
    "Cancelled",
    "RadiosityWarning",
]
