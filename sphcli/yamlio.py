"""Reading user input: text files, YAML with duplicate keys and over-deep nesting refused, and
the short one-line rendering of a user's value in an error message. Every failure is one
`InputError` (or the subclass the caller names) with a one-line message."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Optional

import yaml


class InputError(Exception):
    """A user error in an input file or value; the message is one line."""

    def __init__(self, message: str):
        super().__init__(one_line(message))


def one_line(text: str) -> str:
    """Escape every non-printable character (newlines included) so the text is one line."""
    return "".join(ch if ch.isprintable() else ch.encode("unicode_escape", "backslashreplace").decode("ascii")
                   for ch in text)


def show(value: Any, limit: int = 60) -> str:
    """A short, safe rendering of a user value (YAML spelling for bool/null/inf)."""
    if value is None or isinstance(value, bool):
        return {None: "null", True: "true", False: "false"}[value]
    if isinstance(value, float) and math.isinf(value):
        return ".inf" if value > 0 else "-.inf"
    if isinstance(value, float) and math.isnan(value):
        return ".nan"
    if isinstance(value, int) and value.bit_length() > 100:
        return "a huge integer"
    try:
        text = repr(value)
    except Exception:  # deep nesting, huge ints inside containers, odd objects
        return f"a {type(value).__name__}"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def yaml_problem(exc: BaseException) -> str:
    """The short problem text of a YAML (or other parse) exception."""
    if isinstance(exc, yaml.reader.ReaderError):
        return f"unacceptable character #x{exc.character:04x} at offset {exc.position}"
    problem = getattr(exc, "problem", None) or str(exc) or type(exc).__name__
    if "integer string conversion" in str(problem):
        return "integer literal too long"
    return one_line(str(problem))[:120]


class DuplicateKeyError(yaml.YAMLError):
    """A key written twice in one YAML mapping (PyYAML keeps the last one silently)."""

    def __init__(self, key: Any, first_line: int, second_line: int):
        where = (f"line {first_line}, twice" if first_line == second_line
                 else f"lines {first_line} and {second_line}")
        super().__init__(f"duplicate key {show(key, limit=40)} in a mapping ({where})")
        self.key, self.lines = key, (first_line, second_line)


MAX_YAML_DEPTH = 100   # nesting levels; a case needs 2, and the limit must not hang on the stack


class YAMLTooDeep(yaml.YAMLError):
    """A document nested deeper than MAX_YAML_DEPTH levels."""

    def __init__(self):
        super().__init__("nested too deeply")


class UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's SafeLoader, except that a key repeated in one mapping is an error, and so is a
    document nested more than MAX_YAML_DEPTH levels deep (a fixed limit: whether a deep
    document parses no longer depends on how deep the caller's stack already is).

    Only the keys written in the mapping itself are compared: keys brought in by a merge
    (`<<: *anchor`) may be overridden, as YAML intends.
    """

    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise YAMLTooDeep()
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, int] = {}
            for key_node, _value_node in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                line = key_node.start_mark.line + 1
                try:
                    if key in seen:
                        raise DuplicateKeyError(key, seen[key], line)
                    seen[key] = line
                except TypeError:        # unhashable key: SafeLoader's own error follows
                    continue
        return super().construct_mapping(node, deep=deep)


def safe_load(text: str) -> Any:
    """yaml.safe_load, with a key repeated in a mapping raising DuplicateKeyError."""
    return yaml.load(text, Loader=UniqueKeyLoader)


class _NoDocument:
    """Marker: the YAML text holds no document at all (empty, blanks or comments only)."""


def parse_yaml(text: str, where: str, what: Optional[str] = None, error=InputError) -> Any:
    """Parse YAML (duplicate keys refused) with every failure turned into a one-line `error`.

    With `what` (e.g. "case file"), a text with no document or a null document is an error too.
    """
    try:
        value = _load_document(text)
    except InputError:
        raise
    except DuplicateKeyError as exc:
        raise error(f"{where}: {exc}") from None
    except YAMLTooDeep:
        raise error(f"{where}: malformed YAML (nested too deeply)") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        at = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        raise error(f"{where}: {at}malformed YAML ({yaml_problem(exc)})") from None
    except RecursionError:
        raise error(f"{where}: malformed YAML (nested too deeply)") from None
    except Exception as exc:  # ReaderError (control characters), int() limits on huge literals, ...
        raise error(f"{where}: malformed YAML ({yaml_problem(exc)})") from None
    if what is not None and value is _NoDocument:
        raise error(f"{where}: the {what} is empty (nothing but blank lines or comments); "
                        f"write at least one setting")
    if what is not None and value is None:
        raise error(f"{where}: the {what} holds only null; write at least one setting")
    return None if value is _NoDocument else value


def _load_document(text: str) -> Any:
    """The single YAML document of `text` (duplicate keys refused), or _NoDocument."""
    loader = UniqueKeyLoader(text)
    try:
        node = loader.get_single_node()
        if node is None or (isinstance(node, yaml.ScalarNode) and node.value == ""
                            and node.tag == "tag:yaml.org,2002:null"):   # "" or a bare "---"
            return _NoDocument
        return loader.construct_document(node)
    finally:
        loader.dispose()


def read_text_file(path: str | Path, what: str = "case file", error=InputError) -> str:
    """Read a UTF-8 text file; every problem is `error` with a one-line message."""
    where = str(path)
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise error(f"{where}: no such file") from None
    except IsADirectoryError:
        raise error(f"{where}: is a directory, not a {what}") from None
    except (OSError, ValueError) as exc:
        raise error(f"{where}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{where}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
                    f"{exc.start})") from None
