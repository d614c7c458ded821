"""Small shared helpers: paths, hashing, atomic writes, logging."""
import contextlib
import errno
import fcntl
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("OFFSITE_BUILD_DIR", os.path.join(ROOT, "build"))
OFFSITE = os.path.join(BUILD, "offsite")
RESULTS = os.environ.get("OFFSITE_RESULTS", os.path.join(ROOT, "results"))


class HarnessError(Exception):
    """A failure the user must fix: printed as 'error: ...' with a non-zero exit."""


_log_sink = None


def set_log_sink(sink):
    """Routes log() lines through sink(line) (progress.RunProgress: above its block on a
    terminal); None: straight to stderr."""
    global _log_sink
    _log_sink = sink


def log(msg):
    line = "[%s] %s\n" % (time.strftime("%H:%M:%S"), msg)
    if _log_sink:
        _log_sink(line)
    else:
        sys.stderr.write(line)
        sys.stderr.flush()


def sha256_file(path, chunk=1 << 20):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while True:
            b = f.read(chunk)
            if not b:
                break
            h.update(b)
    return h.hexdigest()


def code_identity(binary):
    """The sha256 of an offsite binary with the git revision it carries (the one `offsite
    --version` prints) and its build id blanked out: builds of the same code at different
    commits, such as a commit that changes only docs or scripts, share it, so cached steps
    outlive them."""
    r = subprocess.run([binary, "--version"], capture_output=True, text=True)
    words = r.stdout.split()
    with open(binary, "rb") as f:
        data = f.read()
    rev = words[-1].encode() if r.returncode == 0 and words else b""
    if len(rev) >= 7 and rev != b"unknown":
        data = data.replace(rev, b"\0" * len(rev))
    # The linker's build id (an ELF note: name "GNU", type 3, a hash of the whole file) follows
    # the revision too.
    note = b"\x04\x00\x00\x00\x14\x00\x00\x00\x03\x00\x00\x00GNU\x00"
    at = data.find(note)
    if at >= 0:
        data = data[:at + len(note)] + b"\0" * 20 + data[at + len(note) + 20:]
    return hashlib.sha256(data).hexdigest()


def sha256_json(obj):
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


_UMASK = os.umask(0)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_path(path, suffix=""):
    """A temporary file name beside path to write to; renamed into place when the block
    ends without an error (with the permissions a plain open() would give it, not mkstemp's
    0600), removed when it raises."""
    d = os.path.dirname(path) or "."
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".partial-", suffix=suffix, dir=d)
    os.fchmod(fd, 0o666 & ~_UMASK)
    os.close(fd)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def make_executable(path):
    """chmod +x as a shell would create an executable: 0777 less the umask."""
    os.chmod(path, 0o777 & ~_UMASK)


def write_atomic(path, text):
    """Writes text to a temporary file beside path, then renames it into place."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)


def write_json(path, obj):
    write_atomic(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


class Measured:
    """What run_measured saw of one program run."""

    def __init__(self, returncode, seconds, cpu_s, peak_rss_mb):
        self.returncode, self.seconds, self.cpu_s, self.peak_rss_mb = returncode, seconds, cpu_s, peak_rss_mb


def run_measured(cmd, folder, env=None, note=""):
    """Runs cmd with its stdout in folder/stdout.txt and its stderr appended to
    folder/log.txt (after a "$ command" line); returns a Measured with the exit code, wall
    seconds, the program's CPU seconds and its peak resident memory (from wait4, the
    program and the children it waited for)."""
    t0 = time.time()
    with open(os.path.join(folder, "log.txt"), "a") as logf, open(os.path.join(folder, "stdout.txt"), "w") as out:
        logf.write("$ %s%s\n" % (" ".join(cmd), "   (%s)" % note if note else ""))
        logf.flush()
        p = subprocess.Popen(cmd, stdout=out, stderr=logf, env=dict(os.environ, **env) if env else None)
        try:
            _, status, usage = os.wait4(p.pid, 0)
        except BaseException:
            p.kill()
            p.wait()
            raise
        p.returncode = os.waitstatus_to_exitcode(status)
    # ru_maxrss is in KiB on Linux.
    return Measured(p.returncode, time.time() - t0, round(usage.ru_utime + usage.ru_stime, 2),
                    round(usage.ru_maxrss / 1024.0, 1))


def tree_bytes(path):
    """The bytes of the files under path (a file: its size); 0 when absent."""
    if os.path.isfile(path):
        return os.path.getsize(path)
    total = 0
    for root, _, files in os.walk(path):
        for f in files:
            try:
                total += os.lstat(os.path.join(root, f)).st_size
            except OSError:
                pass
    return total


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        raise HarnessError("%s: no such file" % path)
    except json.JSONDecodeError as e:
        raise HarnessError("%s: not valid JSON: %s" % (path, e))


def git_revision():
    try:
        rev = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short=12", "HEAD"],
                             capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (subprocess.CalledProcessError, FileNotFoundError):
        return "unknown"


def ensure_built(skip_setup=False):
    """Runs scripts/setup (installs missing packages, builds) unless told not to."""
    if not skip_setup:
        r = subprocess.run([os.path.join(ROOT, "scripts", "setup")])
        if r.returncode != 0:
            raise HarnessError("scripts/setup failed (exit %d)" % r.returncode)
    if not os.path.exists(OFFSITE):
        raise HarnessError("%s: not built; run scripts/setup" % OFFSITE)


_held = threading.local()  # the lock files this thread holds: path -> depth


@contextlib.contextmanager
def file_lock(path, waiting=None):
    """An exclusive flock(2) on path (created when missing) for the block: between threads
    and processes, and between machines on a shared filesystem whose client maps flock to
    byte-range locks (Linux NFS does). A thread that holds it may take it again (like an
    RLock). The kernel drops it when its holder dies, so a killed process never leaves it
    held. waiting: logged once when another holder makes us wait."""
    held = _held.__dict__.setdefault("paths", {})
    if held.get(path):
        held[path] += 1
        try:
            yield
        finally:
            held[path] -= 1
        return
    with open(path, "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if waiting:
                log(waiting)
            fcntl.flock(f, fcntl.LOCK_EX)
        held[path] = 1
        try:
            yield
        finally:
            held[path] = 0
            fcntl.flock(f, fcntl.LOCK_UN)


def describe_os_error(e):
    """One line for an OSError that reached a command's top: the file, what failed, and that
    finished steps are kept (the cache renames a step's folder only when it succeeded)."""
    where = e.filename or "?"
    hint = " (free some space, e.g. delete results/cache/, then run the same command again)" \
        if e.errno == errno.ENOSPC else ""
    return "%s: %s; finished steps are kept%s" % (where, e.strerror or e, hint)
