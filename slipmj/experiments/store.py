"""The run folder: every file a run writes or reads, in one place.

A run folder (default ``runs/<name>_<backend>``) holds::

    config.yaml     the resolved experiment (re-runnable: ``slipmj run config.yaml``)
    results.csv     one row per (variation, controller, gain pair): kp, ki, mnf, tsd, ...
    pareto.csv      the rows of results.csv on their group's Pareto front, by MNF
    timeseries.npz  recorded v, slip, f_n (time_response experiments only)
    figures/*.png   the figures (slipmj.figures.experiment)
    snapshots/*.png pictures of the MuJoCo grasp (experiments with ``snapshots:``)
    run.json        what the last invocation computed, reused and rejected, and how long
    manifest.json   size and SHA-256 of each file above, and the software versions (slipmj,
                    MuJoCo, NumPy, Python): written last, it makes them one run
    parts/*.npz     finished chunks, named by a hash of everything that determines them
    .lock           held by the run writing the folder (one writer at a time)

Why a manifest: a run writes its config and tables when it ends, file by file. A run
interrupted while writing them, two runs into one folder, or a file damaged or cut
later would otherwise leave a config beside tables it did not make, and readers would
take them for one run. Readers (``slipmj feasible``, ``slipmj report``) read each file
through :meth:`RunFolder.read_bytes`, which checks it against the manifest and raises
:class:`~slipmj.errors.DamagedFileError` naming the file that does not match (or
:class:`~slipmj.errors.RunFolderError` while a run is writing the folder).

Every file is written atomically (:mod:`slipmj.atomic`).

A run folder is slipmj's alone:

* **No links.** A symbolic link among its files (``.lock``, a table, ``parts/`` or a
  file in it) is refused before anything is written, and never followed when reading:
  a link could make a run write outside the folder (a linked ``.lock`` once overwrote a
  file elsewhere with a pid).
* **One command per folder.** The writer that takes the lock first leaves ``.slipmj``
  (``{"command": "run"}``), and the manifest names the command too; another command
  (``slipmj crossval --out`` over a sweep) refuses to write there.
* **Finished or refused.** A writer removes the manifest before it rewrites the tables,
  so a run that fails midway leaves a folder without one; readers
  (:meth:`RunFolder.require_folder`) refuse every folder without a manifest, saying
  whether a run stopped there unfinished.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import io
import json
import os
import shutil
import stat
import zipfile
from pathlib import Path

import numpy as np
import yaml

from slipmj.atomic import atomic_write, check_output_folder
from slipmj.core.versions import software
from slipmj.errors import DamagedFileError, OutputError, RunFolderError
from slipmj.experiments.tables import decode_utf8 as _decode
from slipmj.experiments.tables import parse_table
from slipmj.safe_input import BoundedLoader, NotRegularFile, Refused, file_kind, read_file

CONFIG = "config.yaml"
RESULTS = "results.csv"
PARETO = "pareto.csv"
TIMESERIES = "timeseries.npz"
RUN_INFO = "run.json"
MANIFEST = "manifest.json"
LOCK = ".lock"
#: Left by the first command that writes the folder: ``{"command": "run"}``.
OWNER = ".slipmj"
#: Largest file of a run folder read back, bytes (the paper's grid: results.csv ~10 MB).
MAX_RUN_FILE_BYTES = 4 << 30
#: Names a run folder may hold (files and folders), each checked for links.
_OWN_NAMES = (
    CONFIG,
    RESULTS,
    PARETO,
    TIMESERIES,
    RUN_INFO,
    MANIFEST,
    LOCK,
    OWNER,
    "parts",
    "figures",
    "snapshots",
    "search",
)
#: The folders a run writes into: each must be a real folder inside the run folder.
SUBFOLDERS = ("parts", "figures", "snapshots", "search")
#: Bumped when manifest.json changes meaning.
MANIFEST_FORMAT = 1


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class RunFolder:
    """The files of one run folder; nothing is created until something is written."""

    def __init__(self, path):
        self.path = Path(path)
        self._manifest: dict | None = None
        self._manifest_read = False
        self._command: str | None = None  # the command holding the lock, once claimed

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    # -- places ----------------------------------------------------------------------

    def file(self, name: str) -> Path:
        return self.path / name

    @property
    def parts_dir(self) -> Path:
        return self.path / "parts"

    @property
    def figures_dir(self) -> Path:
        return self.path / "figures"

    @property
    def snapshots_dir(self) -> Path:
        return self.path / "snapshots"

    def part_path(self, key: str) -> Path:
        return self.parts_dir / f"{key}.npz"

    def has(self, name: str) -> bool:
        return self.file(name).is_file()

    def expects(self, name: str) -> bool:
        """True if file ``name`` is there, or the finished run's manifest says it should
        be (reading it then says it is missing)."""
        return self.has(name) or name in (self.manifest() or {})

    def require_folder(self) -> None:
        """Raises :class:`RunFolderError` unless the folder holds a finished run: it
        exists, and has a manifest (for readers; a folder without one was made by hand,
        by an older slipmj, or by a run that stopped before it finished)."""
        if not self.path.exists():
            raise RunFolderError(f"{self.path}: no such folder")
        if not self.path.is_dir():
            raise RunFolderError(f"{self.path}: is a file, expected a run folder")
        self.check_no_links()  # a reader follows no link either
        if self.manifest() is None:
            writer = self.writer()
            if writer is not None:
                raise RunFolderError(
                    f"{self.path}: a slipmj run{writer} is writing it now; "
                    "read it when that run ends"
                )
            why = (
                "the slipmj command that writes it stopped before it finished"
                if self.file(OWNER).is_file()
                else "not a finished slipmj run folder (made by hand or by an older slipmj)"
            )
            raise RunFolderError(
                f"{self.path}: no {MANIFEST}: {why}; rerun slipmj run into "
                "it (finished chunks are reused)"
            )

    def check_no_links(self) -> None:
        """Raises :class:`RunFolderError` if any of the folder's own names, or a file in
        its ``parts/``, ``figures/`` or ``snapshots/``, is a symbolic link."""
        if not self.path.is_dir():
            return
        for name in _OWN_NAMES:
            _no_link(self.file(name))
        for name in SUBFOLDERS:
            sub = self.file(name)
            if sub.is_dir():
                with os.scandir(sub) as entries:
                    for entry in entries:
                        if entry.is_symlink():
                            _no_link(Path(entry.path))

    # -- writers: check, lock --------------------------------------------------------

    def check_writable(self) -> None:
        """Raises :class:`OutputError` unless the folder and its subfolders can be written.

        Called before a run computes anything.
        """
        check_output_folder(self.path)
        self.check_no_links()
        self.check_ours()
        for name in SUBFOLDERS:
            if self.file(name).exists():
                check_output_folder(self.file(name))
        for name in (CONFIG, RESULTS, PARETO, TIMESERIES, RUN_INFO, MANIFEST):
            if self.file(name).is_dir():
                raise OutputError(f"{self.file(name)}: is a folder, expected a file name")

    def check_ours(self) -> None:
        """Raises :class:`RunFolderError` if the folder holds anything and slipmj did not
        make it (no ``.slipmj`` and no manifest): a user's folder given as ``--out``
        (or a link to one) would have its files replaced."""
        if not self.path.is_dir() or self.file(OWNER).is_file() or self.file(MANIFEST).is_file():
            return
        with os.scandir(self.path) as entries:
            held = sorted(e.name for e in entries)
        if held:
            shown = ", ".join(held[:3]) + (f" and {len(held) - 3} more" if len(held) > 3 else "")
            raise RunFolderError(
                f"{self.path}: not empty ({shown}) and not made by slipmj: slipmj writes "
                "only into an empty folder or one of its own runs; choose another --out"
            )

    def free_bytes(self) -> float | None:
        """Free bytes on the disk that holds (or will hold) the folder."""
        place = self.path
        while not place.exists() and place != place.parent:
            place = place.parent
        try:
            return float(shutil.disk_usage(place).free)
        except OSError:
            return None

    @contextlib.contextmanager
    def lock(self, *, wait: bool = False, command: str = "run"):
        """Holds the folder's writer lock for the ``with`` block, for ``command``.

        The lock is an ``flock`` on ``.lock``: the system drops it when its process
        ends, however it ends, so a crashed run never leaves the folder locked. It is
        opened without following a link, and the folder is then claimed for
        ``command`` (:meth:`claim`).

        Args:
          wait: wait for another writer to finish instead of refusing.
          command: the slipmj command that writes (``run``, ``crossval``).

        Raises:
          RunFolderError: another process holds the lock (and ``wait`` is False), the
            lock is a link or not a file, or another command made the folder.
        """
        self.check_ours()
        self.path.mkdir(parents=True, exist_ok=True)
        self.check_no_links()
        try:
            fd = os.open(
                self.file(LOCK), os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o666
            )
        except OSError as err:
            if err.errno == errno.ELOOP:
                _no_link(self.file(LOCK))
            raise
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise RunFolderError(
                f"{self.file(LOCK)}: not a regular file (a run folder's "
                "files are slipmj's alone): remove it"
            )
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                if not wait:
                    raise RunFolderError(
                        f"{self.path}: in use by another slipmj run{self._holder(fd)}; wait "
                        "for it to end, pass --wait to wait for it, or choose another --out"
                    ) from None
                fcntl.flock(fd, fcntl.LOCK_EX)  # Ctrl-C still interrupts the wait
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            self.claim(command)
            yield self
        finally:
            os.close(fd)  # releases the lock

    def owner(self) -> str | None:
        """The command that made the folder: from ``.slipmj``, else from a manifest
        (one written before ``.slipmj`` existed: ``run`` if it lists results.csv,
        ``crossval`` if crossval.json), else None."""
        marker = self.file(OWNER)
        if marker.is_file():
            try:
                data = json.loads(read_file(marker, limit=4096, follow_links=False))
                return str(data["command"])
            except (ValueError, KeyError, TypeError, OSError, NotRegularFile, RecursionError):
                raise DamagedFileError(marker, 'expected {"command": NAME}') from None
        try:
            listed = self._read_manifest_data()
        except DamagedFileError:
            return None
        if listed is None:
            return None
        if listed.get("command"):
            return str(listed["command"])
        files = listed.get("files") or {}
        return "run" if RESULTS in files else "crossval" if "crossval.json" in files else None

    def claim(self, command: str) -> None:
        """Marks the folder as ``command``'s, or refuses if another command made it.
        The caller holds the lock."""
        made_by = self.owner()
        if made_by is not None and made_by != command:
            raise RunFolderError(
                f"{self.path}: made by slipmj {made_by}; slipmj {command} "
                "writes only into its own folders: choose another --out"
            )
        if made_by is None:
            atomic_write(self.file(OWNER), json.dumps({"command": command}) + "\n")
        self._command = command

    def unseal(self) -> None:
        """Removes the manifest before the finished run's files are rewritten: a writer
        that stops midway leaves a folder readers refuse, never a mix. The caller holds
        the lock."""
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.file(MANIFEST))
        self._manifest, self._manifest_read = None, False

    @staticmethod
    def _holder(fd: int) -> str:
        with contextlib.suppress(OSError, ValueError):
            return f" (pid {int(os.pread(fd, 32, 0).decode().strip())})"
        return ""

    def writer(self) -> str | None:
        """`` (pid N)`` if a run holds the writer lock now, else None (never blocks)."""
        try:  # never blocks: a FIFO or a device named .lock opens at once, and is no lock
            fd = os.open(self.file(LOCK), os.O_RDONLY | os.O_NONBLOCK | os.O_NOFOLLOW)
        except OSError:
            return None
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                return None
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
            return None
        except BlockingIOError:
            return self._holder(fd) or " (pid unknown)"
        except OSError:
            return None
        finally:
            os.close(fd)

    # -- config ----------------------------------------------------------------------

    def write_config(self, text: str) -> None:
        atomic_write(self.file(CONFIG), text)

    def config_text(self) -> str:
        return _decode(self.file(CONFIG), self.read_bytes(CONFIG))

    def config(self, *, missing_ok: bool = False) -> dict:
        """config.yaml as a mapping (not validated: see slipmj.experiments.schema).

        ``missing_ok``: {} for a folder without one (unless the manifest lists it).
        """
        path = self.file(CONFIG)
        if missing_ok and not self.expects(CONFIG):
            return {}
        try:
            data = yaml.load(self.config_text(), Loader=BoundedLoader)  # noqa: S506 - safe
        except Refused as err:
            raise DamagedFileError(path, f"not a config slipmj writes ({err})") from None
        except yaml.YAMLError as err:
            raise DamagedFileError(path, f"not valid YAML ({str(err).splitlines()[0]})") from None
        if data is None:
            return {}
        if not isinstance(data, dict):
            raise DamagedFileError(path, "expected a mapping at the top")
        return data

    # -- chunks ----------------------------------------------------------------------

    def save_part(self, key: str, arrays: dict) -> None:
        """Stores a finished chunk; ``key`` (its inputs' hash) is stored inside too, so a
        file copied in under another chunk's name is recognised, and the digest of its
        content (:func:`part_digest`), so a chunk changed since it was written (by hand, a
        tool, damage that keeps the zip readable) is recognised too."""
        buf = io.BytesIO()
        content = {**arrays, "part_key": np.array(key)}
        np.savez(buf, **content, part_sha256=np.array(part_digest(content)))
        atomic_write(self.part_path(key), buf.getvalue())

    def load_part(self, key: str) -> tuple[dict | None, str | None]:
        """``(arrays, None)`` for a stored chunk ``key``; ``(None, None)`` if there is
        none; ``(None, why)`` if the file cannot be read or is another chunk's."""
        path = self.part_path(key)
        if path.is_symlink():
            return None, "a symbolic link (not followed: a run folder's files are its own)"
        try:
            mode = path.lstat().st_mode
        except FileNotFoundError:
            return None, None
        if not stat.S_ISREG(mode):  # never opened: a FIFO would block the run
            return None, f"{file_kind(mode)}, not a regular file"
        try:
            # what it would unpack to, from the zip's directory, before anything is
            # unpacked (a chunk of 1 MB may hold gigabytes of zeros)
            with zipfile.ZipFile(path) as packed:
                unpacked = sum(info.file_size for info in packed.infolist())
            if unpacked > MAX_RUN_FILE_BYTES:
                return None, (
                    f"would unpack to {unpacked:,} bytes, more than the "
                    f"{MAX_RUN_FILE_BYTES:,} slipmj reads back"
                )
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        # A damaged zip fails in many ways (BadZipFile, EOFError, zlib.error, ValueError,
        # KeyError, struct.error, ...): any failure to read it means "compute it again".
        except Exception as err:  # noqa: BLE001
            return None, f"cannot be read, truncated or damaged ({type(err).__name__})"
        digest = arrays.pop("part_sha256", None)
        if digest is None or digest.shape != () or str(digest) != part_digest(arrays):
            return None, "changed since slipmj wrote it (its content differs from its digest)"
        stored = arrays.pop("part_key", None)
        if stored is None or stored.shape != () or str(stored) != key:
            return None, "holds another chunk (its inputs' hash differs from its name)"
        return arrays, None

    # -- tables ----------------------------------------------------------------------

    def write_table(self, name: str, text: str) -> None:
        atomic_write(self.file(name), text)

    def read_table(self, name: str) -> list[dict]:
        """Rows of results.csv or pareto.csv (:func:`~slipmj.experiments.tables.parse_table`),
        checked against the manifest."""
        path = self.file(name)
        rows = parse_table(path, _decode(path, self.read_bytes(name)))
        self._check_sense(name, rows)
        return rows

    def _check_sense(self, name: str, rows: list[dict]) -> None:
        """The tables checked for physical sense and pareto.csv against results.csv
        (:mod:`slipmj.experiments.sense`): a hash proves only who wrote a file."""
        from slipmj.experiments import sense

        other = RESULTS if name == PARETO else PARETO if name == RESULTS else None
        if other is None:
            return
        config = self.config(missing_ok=True)
        duration = config.get("duration")
        duration = float(duration) if isinstance(duration, (int, float)) else None
        both = {name: rows}
        if self.expects(other):
            path = self.file(other)
            both[other] = parse_table(path, _decode(path, self.read_bytes(other)))
        sense.check_tables(
            self.file(RESULTS),
            both.get(RESULTS, []),
            self.file(PARETO),
            both.get(PARETO, []),
            duration=duration,
            first_command=sense.first_command_of(config),
        )

    def write_timeseries(self, arrays: dict) -> None:
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        atomic_write(self.file(TIMESERIES), buf.getvalue())

    # -- run.json --------------------------------------------------------------------

    def write_run_info(self, info: dict) -> None:
        """run.json: ``info`` and the software versions that computed it (``versions``)."""
        info = {**info, "versions": info.get("versions") or software()}
        atomic_write(self.file(RUN_INFO), json.dumps(info, indent=2) + "\n")

    def run_info(self) -> dict:
        """run.json; {} for a folder without one (unless the manifest lists it)."""
        if not self.expects(RUN_INFO):
            return {}
        return _json_object(self.file(RUN_INFO), self.read_bytes(RUN_INFO))

    # -- the manifest ----------------------------------------------------------------

    def write_manifest(self, names) -> None:
        """Records the size and hash of each file ``names`` (relative to the folder, all
        written already); written last, it is what makes them one finished run."""
        files = {}
        for name in names:
            data = self._read_own(name)
            files[name] = {"bytes": len(data), "sha256": sha256(data)}
        command = self._command or self.owner() or "run"
        atomic_write(
            self.file(MANIFEST),
            json.dumps(
                {
                    "format": MANIFEST_FORMAT,
                    "command": command,
                    "versions": software(),
                    "files": files,
                },
                indent=1,
            )
            + "\n",
        )

    def _read_own(self, name: str, limit: int = MAX_RUN_FILE_BYTES) -> bytes:
        """File ``name`` of the folder, read without following a link, bounded."""
        path = self.file(name)
        try:
            return read_file(path, limit=limit, follow_links=False, what="a file slipmj wrote")
        except NotRegularFile as err:
            raise DamagedFileError(
                path, f"{err.reason}; a run folder's files are slipmj's alone"
            ) from None

    def _read_manifest_data(self) -> dict | None:
        path = self.file(MANIFEST)
        if not path.is_file() and not path.is_symlink():
            return None
        return _json_object(path, self._read_own(MANIFEST))

    def _read_manifest(self) -> dict | None:
        path = self.file(MANIFEST)
        data = self._read_manifest_data()
        if data is None:
            return None
        files = data.get("files")
        if (
            data.get("format") != MANIFEST_FORMAT
            or not isinstance(files, dict)
            or not all(
                isinstance(v, dict)
                and isinstance(v.get("bytes"), int)
                and isinstance(v.get("sha256"), str)
                for v in files.values()
            )
        ):
            raise DamagedFileError(
                path, f"expected format {MANIFEST_FORMAT} with a size and sha256 per file"
            )
        for name in files:
            why = name_problem(name)
            if why is not None:
                raise DamagedFileError(path, f"lists {name!r}: {why}")
        return files

    def manifest(self) -> dict | None:
        """``{name: {bytes, sha256}}`` of the finished run, or None if the folder has no
        manifest (readers refuse such a folder: :meth:`require_folder`)."""
        if not self._manifest_read:
            self._manifest = self._read_manifest()  # readers refuse None: require_folder
            self._manifest_read = True
        return self._manifest

    def recorded_sha256(self, name: str) -> str | None:
        """The hash the last finished run recorded for ``name``; None if there is none
        (for a writer deciding what it may reuse: a damaged manifest counts as none)."""
        try:
            entry = (self._read_manifest() or {}).get(name)
        except DamagedFileError:
            return None
        return entry["sha256"] if entry else None

    def listed(self, prefix: str = "") -> list[str]:
        """Names in the manifest that start with ``prefix`` (e.g. ``figures/``)."""
        return sorted(n for n in (self.manifest() or {}) if n.startswith(prefix))

    def read_bytes(self, name: str) -> bytes:
        """The content of file ``name``, checked against the manifest (where there is one).

        Raises:
          DamagedFileError: the file is missing, cut, not the one the finished run
            wrote (it names the file), or ``name`` leads outside the folder.
          RunFolderError: a run is writing the folder right now.
        """
        why = name_problem(name)
        if why is not None:
            raise DamagedFileError(self.file(MANIFEST), f"{name!r}: {why}")
        path = self.file(name)
        manifest = self.manifest()
        want = manifest.get(name) if manifest is not None else None
        if want is not None:  # a file larger than the run wrote is not read at all
            try:
                info = os.lstat(path)
            except OSError:
                info = None  # (reading it says why)
            if info is not None and stat.S_ISREG(info.st_mode) and info.st_size > want["bytes"]:
                self._mismatch(
                    path,
                    f"changed since the run wrote it ({info.st_size:,} bytes, where the run "
                    f"wrote {want['bytes']:,})",
                )
        try:
            data = self._read_own(name)
        except FileNotFoundError:
            if manifest is not None and name in manifest:
                self._mismatch(path, f"missing (listed in {MANIFEST})")
            raise
        if manifest is None:
            return data
        if want is None:
            self._mismatch(path, f"not written by the run that {MANIFEST} records")
        elif len(data) < want["bytes"]:
            self._mismatch(path, f"cut: {len(data):,} of the {want['bytes']:,} bytes the run wrote")
        elif sha256(data) != want["sha256"]:
            self._mismatch(
                path,
                f"changed since the run wrote it (its content differs from "
                f"the hash in {MANIFEST}: another run, or damaged)",
            )
        return data

    def _mismatch(self, path: Path, reason: str):
        writer = self.writer()
        if writer is not None:
            raise RunFolderError(
                f"{self.path}: a slipmj run{writer} is writing it now; read it when that run ends"
            )
        raise DamagedFileError(path, f"{reason}; rerun slipmj run into this folder to rewrite it")

    # -- pictures --------------------------------------------------------------------

    def figures(self) -> list[Path]:
        """The finished run's figures (all PNGs of figures/ in a folder without manifest)."""
        return self._pictures("figures/", self.figures_dir)

    def snapshots(self) -> list[Path]:
        return self._pictures("snapshots/", self.snapshots_dir)

    def _pictures(self, prefix: str, folder: Path) -> list[Path]:
        if self.manifest() is not None:
            names = [n for n in self.listed(prefix) if n.endswith(".png")]
            for n in names:
                self.read_bytes(n)  # checked now: a report must not embed another run's
            return [self.file(n) for n in names]
        return sorted(folder.glob("*.png")) if folder.is_dir() else []


def part_digest(arrays: dict) -> str:
    """SHA-256 of a chunk's arrays: each one's name, dtype, shape and bytes, by name."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def name_problem(name: str) -> str | None:
    """Why ``name`` is not a file name inside a run folder (``figures/fronts.png``), or
    None: a relative posix path of plain parts, no ``..``, no link among its folders."""
    parts = name.split("/")
    if not name or name.startswith("/") or "\\" in name or "\0" in name:
        return "expected a path relative to the run folder"
    if any(p in ("", ".", "..") for p in parts):
        return "expected a path inside the run folder (no '..', '.' or empty parts)"
    if len(parts) > 2 or (len(parts) == 2 and parts[0] not in SUBFOLDERS):
        return f"expected a file of the run folder or of {', '.join(SUBFOLDERS)}"
    return None


def _json_object(path: Path, data: bytes) -> dict:
    try:
        value = json.loads(_decode(path, data))
    except ValueError as err:
        raise DamagedFileError(path, f"not valid JSON ({err})") from None
    except RecursionError:  # JSON nested past Python's recursion limit
        raise DamagedFileError(path, "not valid JSON (nested too deeply)") from None
    if not isinstance(value, dict):
        raise DamagedFileError(path, "expected a JSON object")
    return value


def _no_link(path: Path) -> None:
    """Raises RunFolderError if ``path`` (inside a run folder) is a symbolic link."""
    if path.is_symlink():
        raise RunFolderError(
            f"{path}: a symbolic link inside a run folder (its files are "
            "slipmj's alone; links are never followed): remove it"
        )
