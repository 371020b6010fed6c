"""Claims: how a run proves that a temporary or a lock in a folder is its own.

A run that leaves anything in a folder while it works (a temporary beside an output, the lock
of an animation's frame folder) first makes a **claim** there: ``.raymarch.TOKEN.claim``, where
TOKEN is 16 random hexadecimal digits. The claim is created exclusively
(``O_CREAT | O_EXCL | O_NOFOLLOW``: a file or symbolic link of that name is never opened, let
alone followed), is held with an exclusive flock(2) lock for as long as the run lives (the
kernel drops the lock of a killed process), and holds one JSON object saying who made it:
``{"raymarch": "claim", "token": TOKEN, "pid", "host", "boot", "started", ...}``. Every
temporary of the run is created as exclusively, under a name that carries the token:
``.NAME.TOKEN.XXXXXXXX.tmp``.

:func:`sweep` is the one place where raymarch removes what a run left behind. It removes a
claim, and the temporaries named with its token, only when all of these hold:

* the claim is a regular file (never a link) of at most :data:`MAX_CLAIM_BYTES`, opened without
  following links, whose JSON is a raymarch claim carrying the token of its own name;
* no one holds its lock, and the process that made it is gone: on this machine and since this
  boot, its process id is dead or now belongs to a process started at another time; made on
  another machine, or where processes cannot be looked up, untouched for :data:`STALE_AFTER_S`;
* what is removed is a regular file (looked at without following links).

Any other file is left alone, whatever its name: a user's ``.out.png.123.abcdefgh.tmp`` or
``.raymarch.run.x`` survives every command. A run removes its own claim and temporaries when it
is done, so a finished run leaves nothing behind.
"""

from __future__ import annotations

import atexit
import errno
import fcntl
import json
import os
import re
import secrets
import socket
import stat
import string
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from .interrupts import uninterrupted

#: A claim whose process cannot be looked up (another machine) is stale after this long untouched;
#: a live run touches its claim whenever it makes a temporary.
STALE_AFTER_S = 24 * 3600
#: Largest claim read back; a claim takes about 200 bytes.
MAX_CLAIM_BYTES = 4096

CLAIM = re.compile(r"\.raymarch\.([0-9a-f]{16})\.claim")
TEMPORARY = re.compile(r"\..+\.([0-9a-f]{16})\.[0-9a-z]{8}\.tmp", re.DOTALL)
_CREATE = os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
_OPEN = os.O_RDWR | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) \
    | getattr(os, "O_CLOEXEC", 0)
_LETTERS = string.ascii_lowercase + string.digits


def claim_name(token: str) -> str:
    """The file name of the claim with ``token``."""
    return f".raymarch.{token}.claim"


def _read(path: str) -> str | None:
    try:
        with open(path, encoding="ascii", errors="replace") as handle:
            return handle.read(4096)
    except OSError:
        return None


def _boot() -> str | None:
    text = _read("/proc/sys/kernel/random/boot_id")
    return text.strip() if text else None


def _started(pid: int) -> int | None:
    """When process ``pid`` started (clock ticks since boot), None where it is not there or
    there is no /proc to ask."""
    text = _read(f"/proc/{pid}/stat")
    if not text or ")" not in text:
        return None
    fields = text.rsplit(")", 1)[1].split()
    try:
        return int(fields[19])  # field 22 of proc(5), counting from the state (field 3)
    except (IndexError, ValueError):
        return None


_PROC = os.path.isdir("/proc/self") and _started(os.getpid()) is not None


def identity() -> dict[str, Any]:
    """Who this process is: its id, machine, boot and start time (what a claim records)."""
    return {"pid": os.getpid(), "host": socket.gethostname(), "boot": _boot(), "started": _started(os.getpid())}


class Claim:
    """A claim of this process in ``folder``: its token names the temporaries it makes; it is
    held (flock) until :meth:`release`, which removes it and whatever temporaries are left."""

    def __init__(self, folder: Path, token: str, descriptor: int, record: dict[str, Any]) -> None:
        self.folder = folder
        self.token = token
        self.record = record
        self._descriptor: int | None = descriptor
        self._made: set[Path] = set()
        self._guard = threading.Lock()

    @property
    def path(self) -> Path:
        """The claim's file."""
        return self.folder / claim_name(self.token)

    def touch(self) -> None:
        """Mark the claim as in use now (what a machine that cannot look up our process goes by)."""
        if self._descriptor is not None and os.utime in os.supports_fd:
            try:
                os.utime(self._descriptor)
            except OSError:
                pass

    def temporary(self, name: str) -> Path:
        """A new, empty temporary for the output ``name``: ``.NAME.TOKEN.XXXXXXXX.tmp``, created
        exclusively (mode 0600), so that nothing already there is opened or followed."""
        for _ in range(100):
            path = self.folder / f".{name}.{self.token}.{''.join(secrets.choice(_LETTERS) for _ in range(8))}.tmp"
            with uninterrupted():  # made and recorded as made, or neither
                with self._guard:
                    self._made.add(path)  # before it exists: whatever happens, release clears it
                try:
                    os.close(os.open(path, os.O_WRONLY | _CREATE, 0o600))
                except FileExistsError:  # someone's file of that name: not ours, never touched
                    self.forget(path)
                    continue
                except OSError:  # a folder that refuses it: nothing made
                    self.forget(path)
                    raise
            self.touch()
            return path
        raise FileExistsError(errno.EEXIST, "no free temporary name", str(self.folder))

    def forget(self, path: Path) -> None:
        """``path`` was renamed into place or removed: it is no longer this claim's to clear up."""
        with self._guard:
            self._made.discard(path)

    def release(self) -> None:
        """Remove the temporaries still left (an interrupted write) and the claim itself."""
        with uninterrupted():
            with self._guard:
                made, self._made = self._made, set()
            for path in made:
                _unlink_regular(path)
            descriptor, self._descriptor = self._descriptor, None
            if descriptor is None:
                return
            try:
                if _same_file(self.path, os.fstat(descriptor)):
                    os.unlink(self.path)
            except OSError:
                pass
            finally:
                os.close(descriptor)


def make_claim(folder: Path, **fields: Any) -> Claim:
    """A new claim of this process in ``folder``, with ``fields`` added to its record; raises
    OSError where the folder cannot take it."""
    folder = Path(folder)
    for _ in range(100):
        token = secrets.token_hex(8)
        path = folder / claim_name(token)
        with uninterrupted():  # a claim made is a claim returned (or removed again)
            try:
                descriptor = os.open(path, os.O_RDWR | _CREATE, 0o644)
            except FileExistsError:
                continue
            try:
                try:
                    fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError as error:  # a file system without locks: the record alone tells
                    if error.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                        raise
                record = {"raymarch": "claim", "token": token, **identity(), "made": time.time(), **fields}
                os.write(descriptor, (json.dumps(record, sort_keys=True) + "\n").encode())
            except BaseException:
                os.close(descriptor)
                _unlink_regular(path)
                raise
            return Claim(folder, token, descriptor, record)
    raise FileExistsError(errno.EEXIST, "no free claim name", str(folder))


_shared: dict[tuple[int, int, int], list[Any]] = {}
_shared_guard = threading.Lock()


@contextmanager
def claimed(folder: Path) -> Iterator[Claim]:
    """This process's claim in ``folder`` for temporaries, shared by every thread and nested
    use; made on first use, released when the last use ends."""
    folder = Path(folder) if str(folder) else Path(".")
    status = os.stat(folder)
    key = (os.getpid(), status.st_dev, status.st_ino)  # a forked child makes claims of its own
    with uninterrupted(), _shared_guard:
        entry = _shared.get(key)
        if entry is None:
            entry = _shared[key] = [make_claim(folder, purpose="temporaries"), 0]
        entry[1] += 1
    claim: Claim = entry[0]
    try:
        yield claim
    finally:
        with uninterrupted():
            with _shared_guard:
                entry[1] -= 1
                last = entry[1] == 0
                if last:
                    del _shared[key]
            if last:
                claim.release()


@atexit.register
def _release_all() -> None:
    """At exit, whatever a run could not clear up itself (a write cut short between two steps)."""
    with _shared_guard:
        mine = [key for key in _shared if key[0] == os.getpid()]
        entries = [_shared.pop(key) for key in mine]
    for claim, _ in entries:
        claim.release()


# -- looking at claims ----------------------------------------------------------------------------
def _same_file(path: Path, status: os.stat_result) -> bool:
    try:
        now = os.stat(path, follow_symlinks=False)
    except OSError:
        return False
    return (now.st_dev, now.st_ino) == (status.st_dev, status.st_ino)


def _unlink_regular(path: Path) -> bool:
    """Remove ``path`` if it is a regular file (links are not followed); whether it was."""
    try:
        if not stat.S_ISREG(os.stat(path, follow_symlinks=False).st_mode):
            return False
        os.unlink(path)
        return True
    except OSError:
        return False


def _gone(record: dict[str, Any], status: os.stat_result) -> bool:
    """Whether the process that wrote ``record`` is gone (see the module's rules)."""
    here = identity()
    pid = record.get("pid")
    if record.get("host") != here["host"] or not isinstance(pid, int) or isinstance(pid, bool) or pid <= 0:
        return time.time() - status.st_mtime > STALE_AFTER_S
    if record.get("boot") and here["boot"] and record["boot"] != here["boot"]:
        return True  # the machine has been restarted since
    if _PROC:
        started = _started(pid)
        return started is None or started != record.get("started")
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:
        pass
    return time.time() - status.st_mtime > STALE_AFTER_S  # alive, or an id reused: only age tells


@contextmanager
def _opened(folder: Path, token: str) -> Iterator[tuple[dict[str, Any] | None, bool, os.stat_result | None]]:
    """The claim ``token`` in ``folder`` opened without following links: (its record, or None
    for a file that is no raymarch claim; whether it is stale, its lock then held by us; status)."""
    path = folder / claim_name(token)
    try:
        descriptor = os.open(path, _OPEN)
    except (OSError, ValueError):  # gone, a link (ELOOP), a folder, someone else's
        yield None, False, None
        return
    try:
        status = os.fstat(descriptor)
        record: Any = None
        if stat.S_ISREG(status.st_mode) and status.st_size <= MAX_CLAIM_BYTES:
            try:
                record = json.loads(os.read(descriptor, MAX_CLAIM_BYTES + 1).decode())
            except (OSError, ValueError):
                record = None
        if not (isinstance(record, dict) and record.get("raymarch") == "claim" and record.get("token") == token):
            yield None, False, status
            return
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield record, False, status  # held: its run is alive
            return
        except OSError:
            pass  # no locks here: the record alone tells
        yield record, _gone(record, status), status
    finally:
        os.close(descriptor)


def _claims(folder: Path) -> tuple[list[str], list[str]]:
    try:
        names = [entry.name for entry in os.scandir(folder)]
    except OSError:
        return [], []
    tokens = [m.group(1) for m in map(CLAIM.fullmatch, names) if m]
    return tokens, names


def sweep(folder: Path) -> list[Path]:
    """Remove the claims in ``folder`` whose runs are gone and the temporaries named with their
    tokens (regular files only); returns the temporaries removed."""
    folder = Path(folder) if str(folder) else Path(".")
    tokens, names = _claims(folder)
    removed: list[Path] = []
    for token in tokens:
        with _opened(folder, token) as (record, stale, status):
            if record is None or not stale or status is None:
                continue
            for name in names:
                match = TEMPORARY.fullmatch(name)
                if match and match.group(1) == token and _unlink_regular(folder / name):
                    removed.append(folder / name)
            if _same_file(folder / claim_name(token), status):
                _unlink_regular(folder / claim_name(token))
    return removed


def live_records(folder: Path) -> list[dict[str, Any]]:
    """The records of the claims in ``folder`` whose runs are (or may be) alive."""
    folder = Path(folder) if str(folder) else Path(".")
    found = []
    for token in _claims(folder)[0]:
        with _opened(folder, token) as (record, stale, _):
            if record is not None and not stale:
                found.append(record)
    return found
