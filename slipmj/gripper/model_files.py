"""Every file a MuJoCo model is compiled from, read by slipmj, never by MuJoCo.

MuJoCo opens the files a model refers to (includes, meshes, textures, height fields,
skins, sub-models) itself, with none of the rules slipmj keeps for its own inputs: a FIFO
hangs it for ever, a 2 GB sparse file is read as "Empty file", and a model file's bytes
say nothing about the size of the model it compiles to. So slipmj reads them instead:

* :func:`read` finds the files by scanning the MJCF text (:func:`references`, comments
  skipped; MuJoCo accepts ``--`` inside comments, which Python's XML parsers refuse, so
  no XML parser is used), and reads each with :func:`slipmj.safe_input.read_file`:
  regular files only, each of at most :data:`MAX_MJCF_BYTES` (MJCF) or
  :data:`MAX_ASSET_BYTES` (an asset), at most :data:`MAX_FILES` files and
  :data:`MAX_TOTAL_BYTES` in all; a resource name with a scheme (``package://...``) is
  refused. The result, :class:`ModelFiles`, is the exact list of files and their bytes:
  what a chunk's key hashes (:meth:`ModelFiles.digest`).
* :meth:`ModelFiles.spec` hands MuJoCo those bytes in a virtual file system (``MjVfs``)
  rooted in a private, empty temporary folder, so that a lookup MuJoCo falls back to the
  disk for finds nothing there; :func:`compile_spec` compiles with the same VFS.
* The model's size is bounded before MuJoCo's parser sees it: ``<replicate>`` copies
  (parsed in time quadratic in their number: 10,000 bodies took 10 s, 30,000 took 150 s)
  are counted from the text and refused past :data:`MAX_REPLICATED`; then the model is
  parsed and compiled once in a child process limited to :data:`VET_SECONDS` and
  :data:`VET_MEMORY_BYTES` of address space (:func:`vet`): a height field, a texture
  or a flex too large for this machine, or anything else that would hang or exhaust the
  parser, is refused in one line, and this process never starts it. The verdict is kept
  per content digest, so a model is vetted once per process.

Every refusal is a :class:`~slipmj.errors.ModelError`, one line naming the file.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import posixpath
import re
import select
import shutil
import signal
import tempfile
import time
import weakref
from dataclasses import dataclass
from pathlib import Path

import mujoco

from slipmj.errors import ModelError, one_line
from slipmj.gripper import mujoco_log
from slipmj.safe_input import NotRegularFile, read_file

mujoco_log.route()  # MuJoCo's warnings as slipmj's lines, and no MUJOCO_LOG.TXT

#: Largest MJCF file read (the main file or an include), bytes: a hand-written scene is
#: a few kB; Menagerie's largest model files are under 100 kB.
MAX_MJCF_BYTES = 4 << 20
#: Largest asset file read (a mesh, a texture, a height field, a skin), bytes.
MAX_ASSET_BYTES = 64 << 20
#: Most files one model may be compiled from.
MAX_FILES = 1000
#: Most bytes one model may be compiled from, all files together.
MAX_TOTAL_BYTES = 256 << 20
#: Most elements ``<replicate>`` may create in one model (its count times the elements
#: it repeats, nested counts multiplied): MuJoCo's parser takes 0.2 s for 1,000.
MAX_REPLICATED = 4096
#: Wall-clock seconds the vetting child may take to parse and compile a model (the
#: shipped scenes take about 0.01 s, a Menagerie hand about 1 s).
VET_SECONDS = 30.0
#: Address space the vetting child may add to its parent's, bytes.
VET_MEMORY_BYTES = 2 << 30

#: Attributes that name a file: ``file`` (include, mesh, hfield, skin, texture, model,
#: flexcomp) and a cube texture's six faces.
_FILE_ATTRIBUTES = frozenset(
    ("file", "fileright", "fileleft", "fileup", "filedown", "filefront", "fileback")
)
_DIR_ATTRIBUTES = ("meshdir", "texturedir", "assetdir")

_COMMENT = re.compile(r"<!--.*?-->", re.S)
_CDATA = re.compile(r"<!\[CDATA\[.*?\]\]>", re.S)
_DECLARATION = re.compile(r"<[?!][^>]*>")
_TAG = re.compile(r"<\s*(/?)\s*([A-Za-z_][\w.:-]*)((?:[^>\"']|\"[^\"]*\"|'[^']*')*)>")
_ATTRIBUTE = re.compile(r"([A-Za-z_][\w.:-]*)\s*=\s*(?:\"([^\"]*)\"|'([^']*)')")
_ENTITY = re.compile(r"&(#x[0-9A-Fa-f]+|#[0-9]+|lt|gt|amp|quot|apos);")
_NAMED = {"lt": "<", "gt": ">", "amp": "&", "quot": '"', "apos": "'"}
#: A resource name with a scheme (``package://a/b.stl``, ``http:``): MuJoCo hands it to
#: a resource provider, which slipmj does not read through.
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")


def _unescape(text: str) -> str:
    def one(m: re.Match) -> str:
        name = m.group(1)
        if name.startswith("#x"):
            return chr(int(name[2:], 16))
        if name.startswith("#"):
            return chr(int(name[1:]))
        return _NAMED[name]

    try:
        return _ENTITY.sub(one, text)
    except (ValueError, OverflowError):  # a character reference out of range
        return text


@dataclass(frozen=True)
class Tag:
    """One start, end or empty tag of an MJCF text: its element and attributes."""

    name: str
    attributes: dict
    end: bool  # </name>
    empty: bool  # <name ... />
    line: int


def tags(text: str) -> list[Tag]:
    """The tags of an MJCF text, in order, without comments, CDATA and declarations
    (a comment ends at the first ``-->``, as in MuJoCo's parser)."""

    def blank(m: re.Match) -> str:  # keeps line numbers
        return "\n" * m.group(0).count("\n")

    text = _DECLARATION.sub(blank, _CDATA.sub(blank, _COMMENT.sub(blank, text)))
    found = []
    for m in _TAG.finditer(text):
        body = m.group(3)
        empty = body.rstrip().endswith("/")
        attributes = {
            a.group(1): _unescape(a.group(2) if a.group(2) is not None else a.group(3))
            for a in _ATTRIBUTE.finditer(body)
        }
        line = text.count("\n", 0, m.start()) + 1
        found.append(Tag(m.group(2), attributes, bool(m.group(1)), empty, line))
    return found


@dataclass(frozen=True)
class References:
    """What one MJCF file refers to: includes, other files, the compiler's folders."""

    includes: tuple[tuple[str, int], ...]  # (file, line)
    files: tuple[tuple[str, str, int], ...]  # (element, file, line)
    dirs: dict  # meshdir / texturedir / assetdir, as given
    strippath: bool | None
    replicated: int  # elements <replicate> creates in this file (nested counts multiplied)


def references(text: str) -> References:
    """The files an MJCF text names (:class:`References`)."""
    includes, files, dirs = [], [], {}
    strippath = None
    stack: list[tuple[str, int]] = []  # open elements: (name, replicate count or 1)
    counted: list[int] = [0]  # elements inside each open replicate, innermost last
    replicated = 0
    for tag in tags(text):
        if tag.end:
            while stack:
                name, count = stack.pop()
                if name == "replicate":
                    inner = counted.pop()
                    replicated += inner * (count - 1)
                    counted[-1] += inner * count
                if name == tag.name:
                    break
            continue
        counted[-1] += 1
        if tag.name == "include" and "file" in tag.attributes:
            includes.append((tag.attributes["file"], tag.line))
        else:
            for key, value in tag.attributes.items():
                if key in _FILE_ATTRIBUTES and value:
                    files.append((tag.name, value, tag.line))
        if tag.name == "compiler":
            for key in _DIR_ATTRIBUTES:
                if key in tag.attributes:
                    dirs[key] = tag.attributes[key]
            if "strippath" in tag.attributes:
                strippath = tag.attributes["strippath"].strip().lower() == "true"
        if not tag.empty:
            count = 1
            if tag.name == "replicate":
                count = _count(tag.attributes.get("count", "1"))
                counted.append(0)
            stack.append((tag.name, count))
    while stack:  # unclosed elements (MuJoCo refuses the file; count them anyway)
        name, count = stack.pop()
        if name == "replicate":
            inner = counted.pop()
            replicated += inner * (count - 1)
            counted[-1] += inner * count
    return References(tuple(includes), tuple(files), dirs, strippath, replicated)


def _count(text: str) -> int:
    try:
        return max(1, int(float(text.split()[0]))) if text.split() else 1
    except (ValueError, OverflowError):
        return 1


# -- reading ----------------------------------------------------------------------------


@dataclass(frozen=True)
class ModelFiles:
    """The files one model is compiled from, as read.

    Attributes:
      main: the main MJCF file (absolute).
      contents: ``{name: bytes}``, ``name`` the file's path relative to ``main``'s
        folder (posix, normalised; ``../x.xml`` for a file outside it), in the order
        they were read, the main file first.
      absolute: ``(path, name)`` of the files the model names by an absolute path
        (MuJoCo looks those up by that path).
    """

    main: Path
    contents: dict
    absolute: tuple = ()

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.contents)

    def digest(self) -> str:
        """SHA-256 over every file's name and bytes: what a stored result was computed
        from (a chunk's key hashes it)."""
        h = hashlib.sha256()
        for name in sorted(self.contents):
            data = self.contents[name]
            h.update(f"{name}\0{len(data)}\0".encode())
            h.update(data)
        return h.hexdigest()

    def spec(self) -> mujoco.MjSpec:
        """The main file parsed by MuJoCo from these bytes only (:func:`vet` first, for
        a file slipmj did not ship); compile it with :func:`compile_spec`."""
        vfs, root = self._vfs()
        try:
            spec = mujoco.MjSpec.from_file(posixpath.join(root, self.main.name), vfs=vfs)
        except ValueError as err:  # MuJoCo reports XML errors as ValueError
            _remove(root)
            raise ModelError(
                f"{self.main}: cannot load the MuJoCo model ({one_line(err)})"
            ) from None
        _VFS[spec] = vfs
        weakref.finalize(spec, _remove, root)
        return spec

    def _vfs(self) -> tuple[mujoco.MjVfs, str]:
        # An empty folder of this process's own: a name MuJoCo does not find in the VFS
        # and looks up on the disk is looked up in it, and finds nothing.
        root = tempfile.mkdtemp(prefix="slipmj-model-")
        vfs = mujoco.MjVfs()
        for name, data in self.contents.items():
            vfs[posixpath.normpath(posixpath.join(root, name))] = data
        for path, name in self.absolute:
            if path not in vfs:
                vfs[path] = self.contents[name]
        return vfs, root


def _remove(root: str) -> None:
    shutil.rmtree(root, ignore_errors=True)


#: The VFS each parsed spec compiles with (it reads its meshes when compiled).
_VFS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def compile_spec(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """``spec.compile()`` with the VFS it was parsed with (:meth:`ModelFiles.spec`).

    Raises:
      ValueError: MuJoCo's compile error.
    """
    vfs = _VFS.get(spec)
    return spec.compile() if vfs is None else spec.compile(vfs=vfs)


def read(main: str | Path) -> ModelFiles:
    """Reads the MJCF file ``main`` and every file it refers to (module docstring).

    Raises:
      ModelError: a file is missing, not a regular file, too large, not UTF-8 MJCF, a
        resource name with a scheme, or past one of the limits; one line naming it.
    """
    main = Path(os.path.abspath(main))
    folder = main.parent
    contents: dict[str, bytes] = {}
    absolute: dict[str, str] = {}
    total = [0]

    def take(path: Path, absolute_path: bool, limit: int, what: str, where: str) -> bytes | None:
        name = Path(os.path.relpath(path, folder)).as_posix()
        if absolute_path:  # MuJoCo looks it up by this path
            absolute.setdefault(path.as_posix(), name)
        if name in contents:
            return None
        if len(contents) >= MAX_FILES:
            raise ModelError(f"{where}: more than {MAX_FILES:,} files in one model")
        said = f"{where}: {path}" if where else str(path)
        try:
            data = read_file(path, limit=limit, what=what)
        except NotRegularFile as err:
            raise ModelError(f"{said}: {err.reason}") from None
        except OSError as err:
            raise ModelError(f"{said}: cannot read it ({err.strerror or err})") from None
        total[0] += len(data)
        if total[0] > MAX_TOTAL_BYTES:
            raise ModelError(
                f"{where}: the model's files hold more than {MAX_TOTAL_BYTES:,} bytes in all"
            )
        contents[name] = data
        return data

    def text_of(path: Path, data: bytes) -> str:
        try:
            return data.decode("utf-8")
        except UnicodeDecodeError as err:
            raise ModelError(f"{path}: not UTF-8 text (byte {err.start}): expected MJCF") from None

    replicated = 0
    # Each model file is its own scope: the main file, and every sub-model (``<model
    # file=...>``), which MuJoCo parses as a model of its own: its includes, meshdir and
    # assets are looked up from its own folder.
    scopes = [(main, False, "")]  # (file, named by an absolute path, where it is named)
    while scopes:
        scope, scope_absolute, scope_where = scopes.pop(0)
        scanned: list[tuple[Path, References]] = []
        pending = [(scope, scope_absolute, scope_where)]
        while pending:
            path, is_absolute, where = pending.pop(0)
            data = take(path, is_absolute, MAX_MJCF_BYTES, "an MJCF file", where)
            if data is None:
                continue
            refs = references(text_of(path, data))
            replicated += refs.replicated
            if replicated > MAX_REPLICATED:
                raise ModelError(
                    f"{path}: <replicate> would create {replicated:,} elements or more, "
                    f"more than the {MAX_REPLICATED:,} a model may have from it (MuJoCo's "
                    "parser takes time quadratic in their number)"
                )
            scanned.append((path, refs))
            for value, line in refs.includes:
                where = f"{path}: line {line}: include {value!r}"
                _no_scheme(value, where)
                # MuJoCo looks an include up beside the file that includes it, then beside
                # the main file (its documented place)
                found = [c for c in _candidates(scope.parent, path.parent, value) if _exists(c)]
                if not found:
                    raise ModelError(f"{where}: no such file (looked beside {scope.name})")
                absolute_include = scope_absolute or os.path.isabs(value)
                pending.extend((c, absolute_include, f"{path}: line {line}") for c in found)

        dirs: dict = {}
        strippath = False
        for _, refs in scanned:
            dirs.update(refs.dirs)
            if refs.strippath is not None:
                strippath = refs.strippath
        prefixes = {""} | {d for d in dirs.values() if d}
        for path, refs in scanned:
            for element, value, line in refs.files:
                where = f"{path}: line {line}: {element} file {value!r}"
                _no_scheme(value, where)
                if element == "model":  # a sub-model: a scope of its own, read next
                    found = [c for c in _candidates(scope.parent, path.parent, value) if _exists(c)]
                    if not found:
                        raise ModelError(f"{where}: no such file (looked beside {scope.name})")
                    sub_absolute = scope_absolute or os.path.isabs(value)
                    scopes.extend((c, sub_absolute, where) for c in found)
                    continue
                names = {value, posixpath.basename(value)} if strippath else {value}
                for v in names:
                    for prefix in prefixes:
                        joined = v if posixpath.isabs(v) else posixpath.join(prefix, v)
                        absolute_asset = scope_absolute or posixpath.isabs(joined)
                        for c in _candidates(scope.parent, path.parent, joined):
                            if _exists(c):
                                take(c, absolute_asset, MAX_ASSET_BYTES, f"a {element} file", where)
    return ModelFiles(main, contents, tuple(absolute.items()))


def _candidates(folder: Path, beside: Path, value: str) -> list[Path]:
    if os.path.isabs(value):
        return [Path(os.path.normpath(value))]
    out = [Path(os.path.normpath(folder / value))]
    other = Path(os.path.normpath(beside / value))
    if other not in out:
        out.insert(0, other)
    return out


def _exists(path: Path) -> bool:
    return os.path.lexists(path)


def _no_scheme(value: str, where: str) -> None:
    if _SCHEME.match(value):
        raise ModelError(
            f"{where}: a resource name with a scheme; slipmj reads only plain files "
            "(give the file's path)"
        )


# -- the bounded first compile ----------------------------------------------------------

#: Content digests of models that compiled within the limits in this process.
_VETTED: set[str] = set()


def vet(files: ModelFiles) -> None:
    """Parses and compiles ``files`` once in a child process limited to
    :data:`VET_SECONDS` and :data:`VET_MEMORY_BYTES`; raises :class:`ModelError` (one
    line) if it fails, is killed or runs out of either. Once per content per process;
    where ``fork`` is missing, nothing is checked."""
    digest = files.digest()
    if digest in _VETTED or not hasattr(os, "fork"):
        return
    read_end, write_end = os.pipe()
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:  # the child: parse and compile, say how it went, and end
        code = 3
        try:
            os.close(read_end)
            _limit_memory(VET_MEMORY_BYTES)
            mujoco.set_mju_user_warning(None)
            with contextlib.suppress(Exception):
                quiet = mujoco.MjLogConfig.get()
                quiet.logto_file, quiet.logto_console = False, False
                quiet.set()
            try:
                mujoco.MjData(compile_spec(files.spec()))  # its arena (size/memory) too
                message, code = b"", 0
            except ModelError as err:
                message = str(err).encode()
            except (ValueError, MemoryError, mujoco.FatalError) as err:
                message = (
                    f"{files.main}: cannot compile the MuJoCo model ({one_line(err)})".encode()
                )
            os.write(write_end, message[:4000])
        finally:
            os._exit(code)
    os.close(write_end)
    try:
        message, status = _wait(pid, read_end, VET_SECONDS)
    finally:
        os.close(read_end)
    seconds = time.monotonic() - t0
    if status is None:
        raise ModelError(
            f"{files.main}: MuJoCo did not parse and compile the model within "
            f"{VET_SECONDS:g} s (slipmj's scenes take a fraction of a second): "
            "too large a model (<replicate>, a height field, a texture, a flex?)"
        )
    if os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0:
        _VETTED.add(digest)
        return
    if message:
        raise ModelError(message.decode("utf-8", "replace"))
    how = (
        f"killed by signal {os.WTERMSIG(status)}"
        if os.WIFSIGNALED(status)
        else f"exit status {os.WEXITSTATUS(status)}"
    )
    raise ModelError(
        f"{files.main}: MuJoCo failed to compile the model ({how} after {seconds:.1f} s, "
        f"within {VET_MEMORY_BYTES >> 20:,} MiB of memory): too large a model?"
    )


def _wait(pid: int, fd: int, seconds: float) -> tuple[bytes, int | None]:
    """The child's message and wait status; (b"", None) after killing it at ``seconds``."""
    deadline = time.monotonic() + seconds
    chunks = []
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return b"", None
        ready, _, _ = select.select([fd], [], [], min(left, 0.5))
        if ready:
            chunk = os.read(fd, 4096)
            if chunk:
                chunks.append(chunk)
                continue
            _, status = os.waitpid(pid, 0)  # the pipe closed: the child is ending
            return b"".join(chunks), status
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return b"".join(chunks), status


def _limit_memory(extra: int) -> None:
    """Limits this process's address space to what it has now plus ``extra`` bytes."""
    try:
        import resource
    except ImportError:
        return
    now = 0
    with contextlib.suppress(OSError, ValueError), open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmSize:"):
                now = int(line.split()[1]) * 1024
    if not now:
        return
    with contextlib.suppress(ValueError, OSError):
        resource.setrlimit(resource.RLIMIT_AS, (now + extra, now + extra))
