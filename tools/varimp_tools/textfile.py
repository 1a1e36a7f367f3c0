"""Reading a user's text file (CSV demonstrations, push profiles) whole, refusing what is not text with the
file and line named, so that no parser downstream meets undecodable bytes or a NUL."""

import pathlib


class TextFileError(ValueError):
    """The file cannot be read or is not UTF-8 text; the message names the file (and the line)."""


def read_text(path):
    path = pathlib.Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise TextFileError(f"{path}: cannot open: {e.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw.count(b"\n", 0, e.start) + 1
        raise TextFileError(f"{path}:{line}: byte 0x{raw[e.start]:02x} is not UTF-8 text") from None
    if "\0" in text:
        line = text.count("\n", 0, text.index("\0")) + 1
        raise TextFileError(f"{path}:{line}: a NUL byte: not a text file")
    return text
