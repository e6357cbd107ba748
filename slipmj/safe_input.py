"""Reading what a user hands slipmj so that no input can hang it or exhaust the machine.

Two jobs, each bounded before any work is done:

* :func:`read_file`: the bytes of a *regular* file of at most ``limit`` bytes. A FIFO, a
  device (``/dev/zero``), a directory or a socket is refused in one line; so is a file
  past the size cap (read with a bound too, since ``/proc`` files say size 0). The file
  is opened with ``O_NONBLOCK`` so that opening a FIFO does not wait for a writer, and
  checked with ``fstat`` on the open descriptor (what was checked is what is read).
  ``follow_links=False`` refuses a symbolic link too (``O_NOFOLLOW``), for the files of a
  run folder, which are slipmj's alone.
* :class:`BoundedLoader`: PyYAML's safe loader with limits. Aliases may expand at most
  :data:`MAX_ALIAS_NODES` nodes in all (a "billion laughs" file expands 10^9), nesting
  stops at :data:`MAX_DEPTH` (before Python's own recursion limit), a mapping may not
  give a key twice (PyYAML keeps the last one silently), and an integer must fit in 64
  bits (every number ends in numpy). A refusal is :class:`Refused`; :func:`load_yaml`
  turns it and YAML syntax errors into one :class:`~slipmj.errors.ConfigError` line.
  PyYAML follows YAML 1.1, where ``1e-5`` (no dot) is a string; the loader adds YAML
  1.2's float rule, so ``noise_psd: 1e-5`` (an experiment file, a scene description, a
  ``--param``) means the number.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from slipmj.errors import ConfigError, InputError

#: Largest experiment file read, bytes: a file of 1 MiB holds over 10^5 gains already.
MAX_FILE_BYTES = 1 << 20
#: Nodes that aliases (``*name``) may add in all, counting each alias as the size of
#: what it names: generous for a hand-written file, far from a bomb's 10^9.
MAX_ALIAS_NODES = 10_000
#: Deepest nesting of mappings and lists: experiment files need 4.
MAX_DEPTH = 64
#: Largest integer magnitude: numpy's int64.
MAX_INT = 2**63 - 1

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISLNK, "a symbolic link"),
)


def file_kind(mode: int) -> str:
    """``"a FIFO (named pipe)"``, ``"a directory"``, ... for an ``st_mode``."""
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


class NotRegularFile(InputError):
    """The path is not a regular file of an acceptable size: one line, with the path."""

    def __init__(self, path, reason: str):
        self.path, self.reason = str(path), reason
        super().__init__(f"{path}: {reason}")


def read_file(
    path, *, limit: int = MAX_FILE_BYTES, what: str = "a file", follow_links: bool = True
) -> bytes:
    """The content of the regular file ``path``, at most ``limit`` bytes.

    Args:
      path: the file.
      limit: the size cap, bytes.
      what: what was expected, for the message (``"a YAML experiment file"``).
      follow_links: False refuses a symbolic link as the last part of ``path``.

    Raises:
      NotRegularFile: not a regular file, a link (with ``follow_links=False``), or
        larger than ``limit``.
      OSError: it cannot be opened (no such file, no permission).
    """
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    if not follow_links:
        flags |= os.O_NOFOLLOW
    try:
        fd = os.open(path, flags)
    except OSError as err:
        if not follow_links and os.path.islink(path):
            raise NotRegularFile(
                path, f"a symbolic link, expected {what} (slipmj does not follow links here)"
            ) from None
        raise err from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise NotRegularFile(
                path, f"{file_kind(info.st_mode)}, expected {what} (only regular files are read)"
            )
        if info.st_size > limit:
            raise NotRegularFile(
                path, f"{info.st_size:,} bytes, more than the {limit:,} read at most from {what}"
            )
        chunks, total = [], 0
        while True:  # bounded even where st_size says 0 (/proc, a growing file)
            chunk = os.read(fd, min(1 << 16, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:
                raise NotRegularFile(
                    path, f"more than the {limit:,} bytes read at most from {what}"
                )
        return b"".join(chunks)
    finally:
        os.close(fd)


def read_text(
    path, *, limit: int = MAX_FILE_BYTES, what: str = "a file", follow_links: bool = True
) -> str:
    """:func:`read_file` decoded as UTF-8 (``UnicodeDecodeError`` if it is not)."""
    return read_file(path, limit=limit, what=what, follow_links=follow_links).decode("utf-8")


# -- YAML -------------------------------------------------------------------------------


class Refused(InputError):
    """A YAML document past one of :class:`BoundedLoader`'s limits; ``str()`` says where."""

    def __init__(self, mark, reason: str):
        self.mark, self.reason = mark, reason
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        super().__init__(f"{where}{reason}")


class BoundedLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with the limits of this module (see the module docstring)."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._expanded = 0  # nodes added by aliases so far
        self._sizes: dict[int, int] = {}  # id(node) -> nodes in it, aliases expanded

    def _size(self, node) -> int:
        """Nodes in ``node`` with every alias expanded (memoised: linear in the file)."""
        known = self._sizes.get(id(node))
        if known is not None:
            return known
        if isinstance(node, yaml.SequenceNode):
            size = 1 + sum(self._size(n) for n in node.value)
        elif isinstance(node, yaml.MappingNode):
            size = 1 + sum(self._size(k) + self._size(v) for k, v in node.value)
        else:
            size = 1
        self._sizes[id(node)] = size
        return size

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            target = self.anchors.get(event.anchor)
            if target is not None:
                self._expanded += self._size(target)
                if self._expanded > MAX_ALIAS_NODES:
                    raise Refused(
                        event.start_mark,
                        f"aliases expand to more than "
                        f"{MAX_ALIAS_NODES:,} values (an alias "
                        "bomb?): write the values out",
                    )
            return super().compose_node(parent, index)
        if not self.check_event(yaml.SequenceStartEvent, yaml.MappingStartEvent):
            return super().compose_node(parent, index)  # a scalar: no deeper
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise Refused(
                    self.peek_event().start_mark, f"nested more than {MAX_DEPTH} levels deep"
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, Any] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # "<<: *base" keys may be overridden: YAML's merge rule
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:
                    continue  # an unhashable key: SafeConstructor refuses it itself
                if first is not key_node:
                    raise Refused(
                        key_node.start_mark,
                        f"duplicate key {key!r} (first given on line {first.start_mark.line + 1})",
                    )
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node):
        value = super().construct_yaml_int(node)
        if abs(value) > MAX_INT:
            raise Refused(
                node.start_mark,
                f"integer {_short(node.value)} is out of range "
                f"(expected at most {MAX_INT:,} in magnitude)",
            )
        return value


BoundedLoader.add_constructor("tag:yaml.org,2002:int", BoundedLoader.construct_yaml_int)
BoundedLoader.add_implicit_resolver(  # YAML 1.2's floats: 1e-5 as well as 1.0e-5
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                   |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                   |\.[0-9_]+(?:[eE][-+][0-9]+)?
                   |[-+]?\.(?:inf|Inf|INF)
                   |\.(?:nan|NaN|NAN))$""",
        re.VERBOSE,
    ),
    list("-+0123456789."),
)


def _short(text: str, n: int = 40) -> str:
    return text if len(text) <= n else f"{text[:n]}... ({len(text)} digits)"


def load_yaml(text: str, source: str = "<string>", loader: type = BoundedLoader):
    """YAML text -> Python objects, with ``loader`` (a :class:`BoundedLoader` subclass).

    Raises:
      ConfigError: a syntax error or a refusal, one line naming ``source`` and the line.
    """
    try:
        return yaml.load(text, Loader=loader)  # noqa: S506 - a SafeLoader subclass
    except Refused as err:
        raise ConfigError(source, "", str(err)) from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "?"
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ConfigError(source, "", f"YAML syntax error at {where}: {problem}") from None


def read_yaml_file(path, loader: type = BoundedLoader, *, what: str = "a YAML experiment file"):
    """The YAML of the regular file ``path`` (see :func:`read_file`, :func:`load_yaml`).

    Raises:
      ConfigError: not a regular file, too large, unreadable, not UTF-8, not YAML, or
        past a limit; one line naming ``path``.
    """
    source = str(path)
    try:
        text = read_text(Path(path), what=what)
    except NotRegularFile as err:
        raise ConfigError(source, "", err.reason) from None
    except OSError as err:
        raise ConfigError(source, "", f"cannot read the file ({err.strerror or err})") from None
    except UnicodeDecodeError as err:
        raise ConfigError(
            source, "", f"not UTF-8 text (byte {err.start}): expected {what}"
        ) from None
    return load_yaml(text, source, loader)
