"""Reading a user's text file with one clear error for each way it can fail."""

from __future__ import annotations

from pathlib import Path

from legocli.errors import InputFileError


def decode_utf8(data: bytes, path: str, error: type[InputFileError]) -> str:
    """Decode bytes as UTF-8.

    Raises:
        error: at the line of the first byte that is not UTF-8.
    """
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        number = data.count(b"\n", 0, exc.start) + 1
        raise error(path, number, f"expected UTF-8 text, got byte 0x{data[exc.start]:02x} that is not UTF-8") from None


def read_text(path: str | Path, error: type[InputFileError], what: str) -> str:
    """The UTF-8 text of a file.

    Args:
        path: the file.
        error: the typed error to raise (e.g. ``MapFormatError``).
        what: what the file should be, for the message (``"a map.txt file"``).

    Raises:
        error: the file is missing or unreadable (line None), or not UTF-8 (line of the bad byte).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise error(str(path), None, f"file not found; expected {what}") from None
    except OSError as exc:
        raise error(str(path), None, f"cannot read the file: {exc.strerror or exc}") from None
    return decode_utf8(data, str(path), error)
