"""Files that are never half-written, never written over an input, and inputs that are files.

Outputs: :func:`check_writable` fails early, before any work, on an output that could not be
written, that is not a regular file (a device such as ``/dev/null``, a FIFO, a socket, a
folder), or that is the same file as one of the command's inputs (through symbolic and hard
links too); :func:`atomic_path` writes under a temporary name beside the output and renames it
into place, the temporary created exclusively under a name that carries the token of this run's
claim in the folder (:mod:`.claims`); the temporaries that killed runs left in an output's folder
are cleared by the next :func:`check_writable` there, and only those (:func:`claims.sweep`).

Inputs: :func:`open_input` opens only regular files (so a FIFO never blocks and a device is
never read), with an optional size limit. Every failure is one line naming the option and path.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import BinaryIO, Callable, Iterable, Iterator, Union

from ..model.errors import UsageError
from . import claims

PathLike = Union[str, "os.PathLike[str]"]
#: An input of a command: a path, or (option, path) so that messages can name the option.
Input = Union[PathLike, tuple[str, PathLike]]

#: A claim whose process cannot be looked up (made on another machine) is stale after this long.
STALE_AFTER_S = claims.STALE_AFTER_S


class OutputError(OSError):
    """An output path that cannot be written; ``option`` names the CLI option."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(f"{option}: {message}")
        self.option = option


class InputError(UsageError):
    """An input path that cannot be read as a file; ``option`` names the CLI option."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(f"{option}: {message}")
        self.option = option
        self.detail = message


def _reason(error: OSError) -> str:
    """A short reason for an OSError: ENAMETOOLONG and friends in words, no traceback."""
    if error.errno == errno.ENAMETOOLONG:
        return "the file name is too long"
    return str(error.strerror or error).lower() if error.strerror else str(error)


def kind_of(mode: int) -> str:
    """What a file of ``mode`` is, in words, for "is not a regular file" messages."""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a plain file"


def _stat(path: PathLike, option: str, error_class: Callable[[str, str], Exception]) -> os.stat_result | None:
    """``os.stat(path)``, None when nothing is there; other failures as one-line errors."""
    try:
        return os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except ValueError:  # an embedded NUL
        raise error_class(option, f"{str(path)!r} is not a valid file name") from None
    except OSError as error:
        raise error_class(option, f"{path}: {_reason(error)}") from None


# -- inputs ---------------------------------------------------------------------------------------
def check_input(path: PathLike, option: str) -> os.stat_result:
    """The status of ``path`` if it is an existing regular file (links followed), else an
    :class:`InputError`: missing, not a regular file (a FIFO, a device, a folder), too long a name."""
    status = _stat(path, option, InputError)
    if status is None:
        raise InputError(option, f"{path} does not exist")
    if not stat.S_ISREG(status.st_mode):
        raise InputError(option, f"{path} is not a regular file (it is {kind_of(status.st_mode)})")
    return status


def open_input(path: PathLike, option: str, max_bytes: int | None = None) -> BinaryIO:
    """``path`` opened for binary reading, if it is a regular file of at most ``max_bytes``.

    It is checked before it is opened (a device is never opened), opened without blocking (a
    FIFO swapped in meanwhile cannot hang the call) and checked again on the open descriptor.
    """
    check_input(path, option)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        descriptor = os.open(path, flags)
    except OSError as error:
        raise InputError(option, f"{path}: cannot read it ({_reason(error)})") from None
    try:
        status = os.fstat(descriptor)
        if not stat.S_ISREG(status.st_mode):
            raise InputError(option, f"{path} is not a regular file (it is {kind_of(status.st_mode)})")
        if max_bytes is not None and status.st_size > max_bytes:
            raise InputError(option, f"{path} is {status.st_size} bytes, more than the {max_bytes} this input may have")
        if hasattr(os, "set_blocking"):
            os.set_blocking(descriptor, True)
        return os.fdopen(descriptor, "rb")
    except BaseException:
        os.close(descriptor)
        raise


def read_input(path: PathLike, option: str, max_bytes: int) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes`` of them (see :func:`open_input`)."""
    with open_input(path, option, max_bytes) as handle:
        try:
            data = handle.read(max_bytes + 1)
        except OSError as error:
            raise InputError(option, f"{path}: cannot read it ({_reason(error)})") from None
    if len(data) > max_bytes:  # it grew since it was checked
        raise InputError(option, f"{path} is more than the {max_bytes} bytes this input may have")
    return data


def same_file(a: PathLike, b: PathLike) -> bool:
    """Whether ``a`` and ``b`` are one file: each is resolved (every symbolic link on the way
    followed), then they are the same path or the same file (``st_dev`` and ``st_ino``: hard
    links too). Paths that cannot be looked at are not the same file."""
    try:
        first, second = Path(a).resolve(), Path(b).resolve()
    except (OSError, ValueError, RuntimeError):
        return False
    if first == second:
        return True
    try:
        one, other = os.stat(first), os.stat(second)
    except (OSError, ValueError):
        return False
    return (one.st_dev, one.st_ino) == (other.st_dev, other.st_ino)


def _inputs(inputs: Iterable[Input]) -> list[tuple[str, PathLike]]:
    named: list[tuple[str, PathLike]] = []
    for item in inputs:
        if isinstance(item, tuple):
            if item[1] is not None:
                named.append((str(item[0]), item[1]))
        elif item is not None:
            named.append(("input", item))
    return named


# -- outputs --------------------------------------------------------------------------------------
def check_writable(path: PathLike, option: str = "-o", inputs: Iterable[Input] = ()) -> Path:
    """Fail early, before any work, when ``path`` cannot be written: its folder is missing or
    read-only, the name is too long, it exists and is not a regular file (a device, a FIFO, a
    socket, a folder), or it is the same file as one of ``inputs`` (paths, or (option, path)
    pairs, that the command reads). Once it passes, the temporaries that killed runs left for
    ``path`` are removed (:func:`remove_stale_temporaries`)."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    folder_status = _stat(folder, option, OutputError)
    if folder_status is None:
        raise OutputError(option, f"folder {folder} does not exist")
    if not stat.S_ISDIR(folder_status.st_mode):
        raise OutputError(option, f"{folder} is not a folder")
    status = _stat(path, option, OutputError)
    if status is not None:
        if stat.S_ISDIR(status.st_mode):
            raise OutputError(option, f"{path} is a folder, not a file")
        if not stat.S_ISREG(status.st_mode):
            raise OutputError(option, f"{path} exists and is not a regular file (it is {kind_of(status.st_mode)}); "
                                      "raymarch writes only regular files")
        for input_option, input_path in _inputs(inputs):
            if same_file(path, input_path):
                raise OutputError(option, f"{path} is the {input_option} input; write the output to another file")
    if len(path.name.encode(errors="surrogateescape")) > _name_max(folder):
        raise OutputError(option, f"{path}: the file name is too long")
    try:  # probe by writing: permission bits say nothing for root or read-only mounts
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise OutputError(option, f"folder {folder} is not writable ({error.strerror or error})") from None
    remove_stale_temporaries(path)  # once per run: atomic_path itself never scans the folder
    return path


def _name_max(folder: Path) -> int:
    """Longest file name the folder's file system takes, less room for the temporary's affixes."""
    try:
        longest = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):
        longest = 255
    return max(16, int(longest) - 32)  # ".NAME.TOKEN.XXXXXXXX.tmp": 31 more


# -- writing into a folder ------------------------------------------------------------------------
def check_folder_output(folder: PathLike, name: str, owned: Callable[[Path], bool], overwrite: bool = False,
                        option: str = "FOLDER", inputs: Iterable[Input] = ()) -> Path:
    """``folder/name``, the one rule of a command that writes several files into a folder (its
    own names only): nothing may be in that place, or, with ``overwrite``, a regular file that
    ``owned`` recognises as what the command wrote there before. Everything else is refused with
    one line naming it, and never touched: a symbolic link (never followed), a FIFO, a device, a
    socket or a folder in the way, a user's own file, and the command's own file without
    ``overwrite``. The path then passes :func:`check_writable` (with ``inputs``)."""
    path = Path(folder) / name
    try:
        status: os.stat_result | None = os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        status = None
    except ValueError:
        raise OutputError(option, f"{str(path)!r} is not a valid file name") from None
    except OSError as error:
        raise OutputError(option, f"{path}: {_reason(error)}") from None
    if status is not None:
        leave = "raymarch leaves it alone: move it away or use another folder"
        if stat.S_ISLNK(status.st_mode):
            raise OutputError(option, f"{path} is in the way: it is a symbolic link, which raymarch never writes "
                                      f"through; {leave}")
        if not stat.S_ISREG(status.st_mode):
            raise OutputError(option, f"{path} is in the way: it is {kind_of(status.st_mode)}; {leave}")
        if not owned(path):
            raise OutputError(option, f"{path} is in the way: it is not a file this command wrote there before; {leave}")
        if not overwrite:
            raise OutputError(option, f"{path} is there from an earlier run; --overwrite replaces what raymarch "
                                      "wrote there before (or use another folder)")
    return check_writable(path, option, inputs)


def file_inside(folder: PathLike, name: str, option: str) -> Path:
    """``folder/name`` if ``name`` names a regular file inside ``folder``: a relative path (not
    empty, not absolute, no ``..``) every component of which is looked at without following
    links, so that no symbolic link on the way, and none at the end, can lead out of the folder.
    An :class:`InputError` of ``option`` says why not. The rule for files that a file names
    (a texture in a picture's metadata): they are never opened on its word from anywhere else."""
    try:
        relative = Path(name)
        if not name or "\0" in name or relative.is_absolute() or ".." in relative.parts:
            raise InputError(option, "is not a relative path inside the picture's own folder")
        base = Path(folder) if str(folder) else Path(".")
        current = base
        parts = [part for part in relative.parts if part != "."]
        if not parts:
            raise InputError(option, "is not a relative path inside the picture's own folder")
        for index, part in enumerate(parts):
            current = current / part
            try:
                mode = os.lstat(current).st_mode
            except (FileNotFoundError, NotADirectoryError):
                raise InputError(option, f"is not there ({current} does not exist)") from None
            if stat.S_ISLNK(mode):
                raise InputError(option, f"goes through the symbolic link {current}, which raymarch does not follow")
            if index < len(parts) - 1 and not stat.S_ISDIR(mode):
                raise InputError(option, f"is not there ({current} is not a folder)")
            if index == len(parts) - 1 and not stat.S_ISREG(mode):
                raise InputError(option, f"is not a regular file ({current} is {kind_of(mode)})")
        if not current.resolve().is_relative_to(base.resolve()):
            raise InputError(option, "leads out of the picture's own folder")
    except (OSError, ValueError, RuntimeError) as error:
        reason = _reason(error) if isinstance(error, OSError) else "is not a valid file name"
        raise InputError(option, f"cannot be looked at ({reason})") from None
    return current


# -- writing --------------------------------------------------------------------------------------
def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove what killed runs left in ``path``'s folder: the temporaries named with the token of
    a raymarch claim whose run is gone, and that claim (:func:`claims.sweep`); returns the
    temporaries removed. A file merely named like a temporary is never touched, nor are the
    temporaries of a run still writing."""
    path = Path(path)
    return claims.sweep(path.parent if str(path.parent) else Path("."))


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A new temporary beside ``path`` (``.NAME.TOKEN.XXXXXXXX.tmp``, created exclusively, its
    TOKEN that of this process's claim in the folder); renamed onto ``path`` only once the block
    succeeds, removed otherwise (an interruption included). Whatever calls it, what is in the
    place of ``path`` is never replaced unless it is a regular file (or nothing): a device, a FIFO,
    a socket or a folder there is an :class:`OutputError`."""
    path = Path(path)
    status = _stat(path, "-o", OutputError)
    if status is not None and not stat.S_ISREG(status.st_mode):
        raise OutputError("-o", f"{path} exists and is not a regular file (it is {kind_of(status.st_mode)}); "
                                "raymarch writes only regular files")
    with ExitStack() as stack:
        try:
            claim = stack.enter_context(claims.claimed(path.parent))
            temporary = claim.temporary(path.name)
        except OSError as error:
            raise OutputError("-o", f"cannot write {path} ({_reason(error)})") from None
        try:
            yield temporary
            os.chmod(temporary, 0o666 & ~_umask())  # created 0600; outputs get the usual mode
            os.replace(temporary, path)
            claim.forget(temporary)
        except OSError as error:
            _remove(temporary, claim)
            raise OutputError("-o", f"cannot write {path} ({_reason(error)})") from None
        except BaseException:
            _remove(temporary, claim)
            raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _remove(temporary: Path, claim: claims.Claim) -> None:
    try:
        os.unlink(temporary)
    except FileNotFoundError:
        pass
    except OSError:
        return  # the claim's release tries again
    claim.forget(temporary)
