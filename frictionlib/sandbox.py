"""An isolated place for untrusted code: what the grader runs a student's notebook in.

The grader (:mod:`frictionlib.course`) runs every submitted notebook through
:func:`run`, which starts a command inside a `bubblewrap
<https://github.com/containers/bubblewrap>`_ sandbox (Debian's ``bubblewrap``
package, the ``bwrap`` command; ``.ci/run`` installs it):

- **its own namespaces**: no network (only the sandbox's own loopback), its own
  process tree (nothing outside can be seen or signalled), IPC and host name;
- **an unprivileged user**: run as root, the grader drops the sandbox to a uid of
  its own per parallel job (:attr:`Limits.uid_base` + job, no capabilities, no new
  privileges; ``setpriv``); run as another user, bwrap's user namespace maps the
  sandbox's uid 65534 to that user;
- **read-only files**: the system's ``/usr`` (and the ``/lib``, ``/bin`` links), the
  Python installation (``sys.base_prefix``, ``sys.prefix``, the site-packages folders
  on ``sys.path``) and the imported ``frictionlib`` package folder — nothing else of the
  machine: no ``solutions/``, no checkout around the package, no home folder, no other
  submission;
- **a throw-away home**: ``/home/student`` and ``/tmp`` are new memory file systems
  of :attr:`Limits.disk_bytes` each, gone when the sandbox ends; the submission's own
  folder is mounted read-only at ``/submission`` for the command to copy;
- **limits** (``prlimit``, per process): CPU seconds, address space, the largest file,
  the number of processes and threads of the sandbox's user, no core dumps; and the
  caller's wall-clock limit, after which the whole sandbox is killed.

:func:`problem` says why no sandbox can be made on this machine (``None`` when one
can); the grader then refuses to run unless told ``--no-sandbox``
(:data:`NO_SANDBOX_RISK` says what that risks). :func:`explain` turns the errors a
limit causes ("File too large", "Network is unreachable", …) into sentences that
name the limit.

Linux only (bubblewrap is Linux's); nothing here imports above the standard library.
"""

from __future__ import annotations

import functools
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Limits", "SandboxError", "NO_SANDBOX_RISK", "INSTALL_HINT", "HOME", "SUBMISSION",
           "problem", "read_only_paths", "command", "Outcome", "run", "explain"]

#: The sandbox's home folder (a fresh memory file system) and working directory.
HOME = "/home/student"
#: Where the submission's own folder is mounted, read-only, inside the sandbox.
SUBMISSION = "/submission"
#: How to get bubblewrap.
INSTALL_HINT = ("install bubblewrap (Debian/Ubuntu: `apt-get install bubblewrap`; Fedora: "
                "`dnf install bubblewrap`)")
#: What grading without the sandbox risks (printed by ``grade --no-sandbox`` and its refusal).
NO_SANDBOX_RISK = (
    "without the sandbox every submitted notebook runs as you, with your rights: it can read, "
    "change or delete any file you can (solutions/ included, other students' submissions, "
    "your home folder), use the network, and start processes that outlive the grading; only "
    "the time limit and the per-process limits still apply. Use --no-sandbox only on a "
    "throw-away machine or container")

_MIB = 1 << 20


@dataclass(frozen=True)
class Limits:
    """What one sandboxed submission may use.

    Attributes
    ----------
    cpu_seconds : float or None
        CPU time of each process [s] (``RLIMIT_CPU``: a process over it is killed by
        ``SIGXCPU``). None: twice the wall-clock limit (two cores) plus 30 s.
    memory_bytes : int
        Address space of each process [bytes] (``RLIMIT_AS``; an allocation over it
        raises ``MemoryError``). Default 4 GiB: a notebook kernel with numba maps about
        1.5 GiB.
    file_bytes : int
        The largest file a process may write [bytes] (``RLIMIT_FSIZE``: "File too
        large"). Default 256 MiB.
    disk_bytes : int
        Size of each of the sandbox's writable file systems, its home and ``/tmp``
        [bytes] ("No space left on device"). They live in memory. Default 512 MiB.
    processes : int
        Processes and threads of the sandbox's user (``RLIMIT_NPROC``; one more fork
        fails with "Resource temporarily unavailable"). Default 128: a kernel with
        numba's threads uses about 20.
    uid_base : int
        When the grader runs as root: job ``j`` runs as uid ``uid_base + j`` (its own
        uid per parallel job, so that one job's processes do not count against
        another's limit). Default 61000, a range Debian leaves unassigned.

    Examples
    --------
    >>> Limits().memory_bytes // 2**30
    4
    >>> Limits(processes=0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: Limits.processes = 0: must be a whole number ≥ 16 (a notebook kernel needs ...)
    """

    cpu_seconds: float | None = None
    memory_bytes: int = 4096 * _MIB
    file_bytes: int = 256 * _MIB
    disk_bytes: int = 512 * _MIB
    processes: int = 128
    uid_base: int = 61000

    def __post_init__(self) -> None:
        if self.cpu_seconds is not None and not (self.cpu_seconds >= 1):
            raise ValueError(f"Limits.cpu_seconds = {self.cpu_seconds!r}: must be at least 1 s "
                             "(or None for twice the wall-clock limit plus 30 s)")
        for name, low in (("memory_bytes", 256 * _MIB), ("file_bytes", _MIB),
                          ("disk_bytes", 16 * _MIB)):
            value = getattr(self, name)
            if not isinstance(value, int) or value < low:
                raise ValueError(f"Limits.{name} = {value!r}: must be a whole number of bytes "
                                 f"≥ {low // _MIB} MiB")
        if not isinstance(self.processes, int) or self.processes < 16:
            raise ValueError(f"Limits.processes = {self.processes!r}: must be a whole number ≥ "
                             "16 (a notebook kernel needs about 20 threads)")
        if not isinstance(self.uid_base, int) or not 1000 <= self.uid_base <= 4_000_000_000:
            raise ValueError(f"Limits.uid_base = {self.uid_base!r}: must be an unprivileged "
                             "uid (1000 … 4e9)")

    def cpu_for(self, wall_seconds: float) -> int:
        """The CPU-time limit of a run allowed ``wall_seconds`` of wall time [s]."""
        if self.cpu_seconds is not None:
            return int(self.cpu_seconds)
        return int(2 * wall_seconds + 30)

    def describe(self, wall_seconds: float) -> str:
        """The limits as a sentence, e.g. for the grader's report.

        Examples
        --------
        >>> print(Limits().describe(120))  # doctest: +NORMALIZE_WHITESPACE
        270 CPU-s, 4096 MiB of address space and 128 processes per submission; files up
        to 256 MiB, 512 MiB of disk; no network
        """
        return (f"{self.cpu_for(wall_seconds)} CPU-s, {self.memory_bytes // _MIB} MiB of "
                f"address space and {self.processes} processes per submission; files up to "
                f"{self.file_bytes // _MIB} MiB, {self.disk_bytes // _MIB} MiB of disk; "
                "no network")


class SandboxError(RuntimeError):
    """No sandbox can be made here (the message says why and what to do)."""


def _tools():
    """Paths of bwrap, prlimit and setpriv, or None for each one missing."""
    return {name: shutil.which(name) for name in ("bwrap", "prlimit", "setpriv")}


@functools.lru_cache(maxsize=1)
def problem() -> str | None:
    """Why no sandbox can be made on this machine, or None when one can.

    Checks that ``bwrap``, ``prlimit`` (and, as root, ``setpriv``) are there and that a
    trial sandbox starts (a kernel without user namespaces, or a container that forbids
    them, fails here). The answer is cached for the process.

    Returns
    -------
    str or None

    Examples
    --------
    >>> problem() is None or "bubblewrap" in problem() or "sandbox" in problem()
    True
    """
    if not sys.platform.startswith("linux"):
        return f"the sandbox needs Linux (bubblewrap); this is {sys.platform}"
    tools = _tools()
    if tools["bwrap"] is None:
        return f"bubblewrap (bwrap) is not installed: {INSTALL_HINT}"
    needed = ("prlimit", "setpriv") if os.geteuid() == 0 else ("prlimit",)
    missing = [name for name in needed if tools[name] is None]
    if missing:
        return (f"{' and '.join(missing)} not found (util-linux): the sandbox sets its "
                "limits and its user with them")
    trial = command(["true"], limits=Limits(), wall_seconds=10)
    try:
        done = subprocess.run(trial, capture_output=True, text=True, timeout=30, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"a trial sandbox did not start ({type(exc).__name__}: {exc})"
    if done.returncode != 0:
        return (f"a trial sandbox did not start (bwrap exit status {done.returncode}: "
                f"{done.stderr.strip()[-300:]}); user namespaces may be disabled "
                "(sysctl kernel.unprivileged_userns_clone=1) or forbidden by a container")
    return None


def _package_dir():
    return Path(__file__).resolve().parent


def read_only_paths() -> list[Path]:
    """The folders the sandbox sees, read-only, beyond the system's ``/usr``.

    The Python installation (``sys.base_prefix``, ``sys.prefix``), every
    ``site-packages``/``dist-packages`` folder on ``sys.path``, and the folder of this
    ``frictionlib`` package alone — not the checkout around it, which holds
    ``solutions/``. Folders inside another one of the list (or inside ``/usr``) are
    left out.

    Examples
    --------
    >>> paths = read_only_paths()
    >>> _package_dir() in paths and not any((p / "solutions").is_dir() for p in paths)
    True
    """
    wanted = [Path(sys.base_prefix), Path(sys.prefix)]
    wanted += [Path(p) for p in sys.path
               if p and Path(p).name in ("site-packages", "dist-packages")]
    wanted.append(_package_dir())
    found: list[Path] = []
    for path in wanted:
        path = path.resolve()
        if not path.is_dir() or path in found:
            continue
        found.append(path)
    usr = Path("/usr")
    return [p for p in found
            if not any(p != q and q in p.parents for q in found) and usr not in p.parents
            and p != usr]


def _system_args():
    """bwrap arguments for the system: /usr read-only, the /lib and /bin links or folders."""
    args = ["--ro-bind", "/usr", "/usr"]
    for name in ("bin", "sbin", "lib", "lib32", "lib64", "libx32"):
        path = Path("/") / name
        if path.is_symlink():
            args += ["--symlink", os.readlink(path), str(path)]
        elif path.is_dir():
            args += ["--ro-bind", str(path), str(path)]
    for name in ("ld.so.cache", "localtime", "fonts"):  # the dynamic loader, time zone, fonts
        args += ["--ro-bind-try", f"/etc/{name}", f"/etc/{name}"]
    return args


def _bind_args(paths):
    """bwrap arguments that bind ``paths`` read-only at their own place.

    bwrap would create the folders above a bind point with the mode of nothing in
    particular (0700 here); they are made first, 0755, so that the sandbox's user can
    walk through them.
    """
    args, made = [], {Path("/"), Path("/usr")}
    for path in paths:
        for parent in reversed(path.parents):
            if parent not in made:
                args += ["--perms", "0755", "--dir", str(parent)]
                made.add(parent)
        args += ["--ro-bind", str(path), str(path)]
        made.add(path)
    return args


def _environment(uid):
    """The sandbox's whole environment (bwrap --clearenv first: nothing of the grader's)."""
    env = {
        "HOME": HOME, "USER": "student", "LOGNAME": "student", "TMPDIR": "/tmp",
        "PATH": os.pathsep.join([str(Path(sys.executable).parent), "/usr/local/bin",
                                 "/usr/bin", "/bin"]),
        "LANG": "C.UTF-8", "PYTHONDONTWRITEBYTECODE": "1",
        "PYTHONPATH": str(_package_dir().parent),
        # numba's cache: the package folder is read-only here (course copies the
        # instructor's compiled kernels in before the notebook starts).
        "NUMBA_CACHE_DIR": f"{HOME}/.cache/numba",
        "FRICTIONLIB_SANDBOX_UID": str(uid),
    }
    args = ["--clearenv"]
    for key, value in env.items():
        args += ["--setenv", key, value]
    return args


def command(inner: Sequence[str], *, limits: Limits, wall_seconds: float,
            submission: Path | None = None, job: int = 0) -> list[str]:
    """The full command line that runs ``inner`` in a sandbox.

    Parameters
    ----------
    inner : sequence of str
        The command to run inside (e.g. ``[sys.executable, "-m", "frictionlib.course",
        "--sandboxed"]``), as the sandbox's unprivileged user, in :data:`HOME`.
    limits : Limits
    wall_seconds : float
        The wall-clock limit the caller enforces [s] (sets the default CPU limit).
    submission : path, optional
        A file or folder mounted read-only at :data:`SUBMISSION` (a file keeps its name
        inside that folder).
    job : int
        Number of the parallel job (its own uid when the grader runs as root).

    Returns
    -------
    list of str
        ``bwrap … -- [setpriv …] prlimit … -- inner…``

    Examples
    --------
    >>> argv = command(["true"], limits=Limits(), wall_seconds=60)
    >>> argv[0].endswith("bwrap"), "--unshare-net" in argv or "--unshare-all" in argv
    (True, True)
    >>> "/solutions" in " ".join(argv)
    False
    """
    tools = _tools()
    root = os.geteuid() == 0
    uid = limits.uid_base + job if root else 65534
    argv = [tools["bwrap"] or "bwrap"]
    if root:  # no user namespace: it would map the sandbox's user to root outside
        argv += ["--unshare-pid", "--unshare-net", "--unshare-ipc", "--unshare-uts",
                 "--unshare-cgroup-try"]
    else:
        argv += ["--unshare-all", "--uid", str(uid), "--gid", str(uid)]
    argv += ["--die-with-parent", "--new-session"]
    argv += _system_args() + _bind_args(read_only_paths())
    argv += ["--proc", "/proc", "--dev", "/dev",
             "--perms", "1777", "--size", str(limits.disk_bytes), "--tmpfs", "/tmp",
             "--perms", "1777", "--size", str(64 * _MIB), "--tmpfs", "/dev/shm",
             "--perms", "0777", "--size", str(limits.disk_bytes), "--tmpfs", HOME]
    if submission is not None:
        submission = Path(submission).resolve()
        if submission.is_dir():
            argv += ["--ro-bind", str(submission), SUBMISSION]
        else:
            argv += ["--perms", "0755", "--dir", SUBMISSION,
                     "--ro-bind", str(submission), f"{SUBMISSION}/{submission.name}"]
    argv += _environment(uid) + ["--chdir", HOME, "--"]
    if root:
        argv += [tools["setpriv"] or "setpriv", f"--reuid={uid}", f"--regid={uid}",
                 "--clear-groups", "--inh-caps=-all", "--bounding-set=-all", "--no-new-privs"]
    argv += [tools["prlimit"] or "prlimit", f"--cpu={limits.cpu_for(wall_seconds)}",
             f"--as={limits.memory_bytes}", f"--fsize={limits.file_bytes}",
             f"--nproc={limits.processes}", "--core=0", "--"]
    return argv + list(inner)


@dataclass(frozen=True)
class Outcome:
    """What a sandboxed command did.

    Attributes
    ----------
    returncode : int or None
        Exit status (negative: the signal that ended it); None when the wall-clock
        limit stopped it.
    stdout : str
        Its output, at most :attr:`Limits.file_bytes` (the limit applies to it too).
    stderr : str
        The last 4 000 characters of its error output.
    seconds : float
        Wall time [s].
    """

    returncode: int | None
    stdout: str
    stderr: str
    seconds: float


def run(inner: Sequence[str], *, stdin: str = "", wall_seconds: float,
        limits: Limits | None = None, submission: Path | None = None, job: int = 0,
        sandbox: bool = True) -> Outcome:
    """Run ``inner`` in a sandbox (or, ``sandbox=False``, as a plain limited subprocess).

    Parameters
    ----------
    inner : sequence of str
        The command.
    stdin : str
        Given to it on its standard input.
    wall_seconds : float
        Wall-clock limit [s]: then the whole sandbox is killed.
    limits : Limits, optional
    submission : path, optional
        Mounted read-only at :data:`SUBMISSION` (the sandbox only).
    job : int
        Parallel job number (its own uid as root).
    sandbox : bool
        False: no isolation (the grader's ``--no-sandbox``); the per-process limits
        still apply, and the command runs in the caller's environment.

    Returns
    -------
    Outcome

    Raises
    ------
    SandboxError
        ``sandbox=True`` and :func:`problem` says no sandbox can be made.

    Examples
    --------
    >>> out = run(["echo", "hi"], wall_seconds=30, sandbox=False)
    >>> out.returncode, out.stdout
    (0, 'hi\\n')
    """
    import time

    limits = limits or Limits()
    if sandbox:
        why = problem()
        if why is not None:
            raise SandboxError(f"cannot isolate the submissions: {why}. Without isolation, "
                               f"{NO_SANDBOX_RISK}.")
        argv = command(inner, limits=limits, wall_seconds=wall_seconds, submission=submission,
                       job=job)
    else:
        argv = [shutil.which("prlimit") or "prlimit", f"--cpu={limits.cpu_for(wall_seconds)}",
                f"--as={limits.memory_bytes}", f"--fsize={limits.file_bytes}", "--core=0",
                "--", *inner]
        if shutil.which("prlimit") is None:
            argv = list(inner)
    start = time.monotonic()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=out, stderr=err,
                                start_new_session=True)
        returncode: int | None
        try:
            proc.communicate(stdin.encode("utf-8"), timeout=wall_seconds)
            returncode = proc.returncode
        except subprocess.TimeoutExpired:
            _kill(proc)
            returncode = None
        except BrokenPipeError:  # it ended before reading its input
            returncode = proc.wait()
        seconds = time.monotonic() - start
        out.seek(0)
        err.seek(0)
        stdout = out.read(limits.file_bytes).decode("utf-8", "replace")
        err_bytes = err.read()
    stderr = err_bytes[-4000:].decode("utf-8", "replace")
    return Outcome(returncode, stdout, stderr, seconds)


def _kill(proc):
    """Kill a command's whole process group (the sandbox dies with bwrap) and reap it."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


#: Errors that a sandbox limit causes: (text in the error, what it means).
_EXPLAINED = (
    ("File too large", "a file may not exceed {file}"),
    ("No space left on device", "the sandbox's disk holds {disk}"),
    ("Disk quota exceeded", "the sandbox's disk holds {disk}"),
    ("Network is unreachable", "the sandbox has no network"),
    ("Connection refused", "the sandbox has no network (only its own loopback)"),
    ("Temporary failure in name resolution", "the sandbox has no network"),
    ("Name or service not known", "the sandbox has no network"),
    ("Resource temporarily unavailable", "the sandbox allows {processes} processes and threads"),
    ("MemoryError", "each process may use {memory} of address space"),
    ("Cannot allocate memory", "each process may use {memory} of address space"),
    ("Read-only file system", "outside its own folder the submission may not write"),
    ("No such file or directory", "the sandbox shows the submission's own folder, Python and "
                                  "its packages, nothing else of the machine"),
    ("Permission denied", "outside its own folder the submission may not write"),
    ("Operation not permitted", "the sandbox's user has no privileges"),
)


def explain(error: str, limits: Limits | None = None) -> str:
    """An error message with the sandbox limit it hit named, when it hit one.

    Parameters
    ----------
    error : str
        E.g. ``'cell 3 ("f.write(…)") raised OSError: [Errno 27] File too large'``.
    limits : Limits, optional

    Returns
    -------
    str
        ``error`` and, in brackets, what the sandbox allows; ``error`` alone otherwise.

    Examples
    --------
    >>> explain("raised OSError: [Errno 27] File too large")
    'raised OSError: [Errno 27] File too large (sandbox: a file may not exceed 256 MiB)'
    >>> explain("raised ZeroDivisionError: division by zero")
    'raised ZeroDivisionError: division by zero'
    """
    limits = limits or Limits()
    sizes = {"file": f"{limits.file_bytes // _MIB} MiB", "disk": f"{limits.disk_bytes // _MIB} MiB",
             "memory": f"{limits.memory_bytes // _MIB} MiB", "processes": limits.processes}
    for text, meaning in _EXPLAINED:
        if text in error:
            return f"{error} (sandbox: {meaning.format(**sizes)})"
    return error
