"""Warm kernels for the book's build: each chapter's kernel forked from a parent that imported the stack once.

A chapter executes in a kernel of its own (``execute_notebooks: inline``), and a cold kernel spends
1.3 s on this project's machine (3 s on a slower one) starting Python and ipykernel and importing
numpy, scipy, python-control, matplotlib, pandas and labkit before its first cell computes
anything: for 13 chapters, 17 s (``benchmarks/bench_book.py``'s floor). Here one process, the
*fork server*, imports all of it once (and loads labkit's compiled control law),
and each kernel is a fork of it: the kernel starts with the
modules in memory and runs ipykernel exactly as ``python -m ipykernel_launcher -f FILE`` does.

How a kernel gets there (``with WarmKernels(): ...`` around the build, :func:`use`):

- **The launch.** jupyter_client starts every kernel through a kernel provisioner. :class:`WarmProvisioner`
  is the default provisioner for the build's process (and the Sphinx readers it forks): it sends
  the launch it was given (the kernel's arguments, working folder, environment, and its stdout and
  stderr as file descriptors) to the fork server over a Unix socket, and gets the kernel's process
  id back. The kernel is then managed as any local kernel (signals to its process group, its exit
  status reported by the server on the same connection). When the server is not there or refuses,
  the provisioner starts a cold kernel, as jupyter_client's own local provisioner does.
- **Forking is safe here because nothing has started when the server forks.** A fork copies only
  the calling thread: a process that forks while another thread holds a lock (OpenBLAS's thread
  pool, ZMQ's I/O threads, a logging handler) gives a child that can hang, the reason ipykernel's
  own fork proposals were closed. The server runs with ``OPENBLAS_NUM_THREADS=1`` (and the OpenMP
  and MKL equivalents), so that loading OpenBLAS starts no thread pool; it imports ipykernel but
  creates no ZMQ context, kernel, shell or event loop; and it forks only while it has exactly one
  thread (checked in ``/proc/self/task`` and by :mod:`threading`). ZMQ's context, its sockets and
  threads, ipykernel's threads and the IPython shell are all created in the child, after the fork.
- **The kernel is the one a cold start gives.** The server imports under the environment the
  kernels get (the build's own, with ``MPLBACKEND`` as ipykernel sets it), and forks only for a
  launch whose environment is that one (but for ``JPY_PARENT_PID``) and whose command is
  ``<this python> -m ipykernel_launcher ...``: anything else is started cold. The child takes the
  launch's working folder, environment, arguments and stdio, resets the server's signal handlers,
  closes its sockets, draws a new seed for NumPy's global generator (Python's own ``random`` does
  so at every fork), and runs ``ipykernel_launcher`` as ``__main__``. What the server does not
  import is what would bind to a running IPython at import: matplotlib's inline backend (loaded
  by a chapter's first figure, so that it hooks into the kernel's shell as in a cold kernel) and
  ipywidgets (which registers its comm target at import). An import that warns, or a module that
  leaves a thread behind, makes the server refuse: every chapter then starts cold and shows
  that warning as a cold build would.
- **Nothing outlives the build.** A kernel whose launcher closes its connection (its reader
  process ended) is killed, and the server kills the kernels still running when it stops, or
  when the process that started it is gone (within a second).

``tests/test_warm_kernels.py`` compares a warm kernel with a cold one (its ``sys.path``, arguments,
environment, working folder, threads, the IPython shell's hooks of the inline backend, random
seeds) and the pages of a warm build with those of a cold one.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib
import json
import os
import select
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import traceback
import warnings
from pathlib import Path
from typing import Any

#: The variables that keep numerical libraries from starting thread pools (in the server and so in its kernels).
ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: The matplotlib backend ipykernel sets for a kernel when the environment names none.
INLINE_BACKEND = "module://matplotlib_inline.backend_inline"
#: What the server imports once: the chapters' stack and the kernel's own (labkit's modules are added).
PRELOAD = ("numpy", "scipy", "scipy.signal", "scipy.optimize", "scipy.stats", "control", "matplotlib",
           "matplotlib.pyplot", "pandas", "labkit",
           # everything ipykernel.kernelapp imports, but not that module (below)
           "zmq", "zmq.eventloop.zmqstream", "tornado.ioloop", "IPython", "IPython.core.application",
           "IPython.core.profiledir", "IPython.core.shellapp", "jupyter_client.connect", "jupyter_client.session",
           "jupyter_core.paths", "ipykernel.connect", "ipykernel.control", "ipykernel.heartbeat",
           "ipykernel.iostream", "ipykernel.ipkernel", "ipykernel.parentpoller", "ipykernel.shellchannel",
           "ipykernel.zmqshell")
#: Modules a kernel must import itself: ipykernel's application reads the kernel's own JPY_PARENT_PID
#: when it is imported; matplotlib's inline backend and ipywidgets bind to the running IPython.
KERNEL_IMPORTS = ("ipykernel.kernelapp", "matplotlib_inline.backend_inline", "ipywidgets")
#: Environment variables a kernel's launch sets for it alone (the server forks whatever they say).
PER_KERNEL = {"JPY_PARENT_PID", "JPY_SESSION_NAME"}
#: The provisioner's name (jupyter_client's registry of provisioners).
NAME = "labkit-warm-kernel"
LAUNCHER = "ipykernel_launcher"
#: The fork server's socket, while :class:`WarmKernels` runs (the Sphinx readers, forked, inherit it).
_socket_path: str | None = None


def _threads() -> int:
    """Threads of this process, as the OS counts them (threads started by C libraries too)."""
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:  # not Linux: Python's own count
        return threading.active_count()


def _kernel_env(env: dict[str, str]) -> dict[str, str]:
    """The environment as it bears on what the server imported: without the per-kernel variables,
    and with MPLBACKEND as ipykernel sets it when unset."""
    out = {k: v for k, v in env.items() if k not in PER_KERNEL}
    out.setdefault("MPLBACKEND", INLINE_BACKEND)
    return out


# ----------------------------------------------------------------------------- the fork server


class _Server:
    """The fork server's state: its listening socket, the kernels it forked and their connections."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        # bound under another name and renamed once it listens: the launching side waits for the path
        # to appear, and a connect between bind and listen would be refused (a cold kernel for nothing)
        self.listener.bind(path + ".bound")
        self.listener.listen(64)  # launches wait in the backlog while the imports run
        os.rename(path + ".bound", path)
        self.kernels: dict[int, socket.socket | None] = {}  # pid -> the connection of its launch (None: closed)
        self.refusal: str | None = None
        self.env: dict[str, str] = {}
        self.wake_r, self.wake_w = os.pipe()
        os.set_blocking(self.wake_w, False)
        self.parent = os.getppid()  # the process that started the server: when it is gone, so is the server

    def preload(self) -> None:
        """Import the stack once (and load the compiled law); any warning, a thread left running, or a
        module that must bind to a running shell makes the server refuse to fork."""
        os.environ.setdefault("MPLBACKEND", INLINE_BACKEND)
        t0 = time.perf_counter()
        caught: list[str] = []
        show = warnings.showwarning  # the warnings shown, recorded; the filters the imports set are kept
        warnings.showwarning = lambda message, category, *_, **__: caught.append(f"{category.__name__}: {message}")
        try:
            for name in PRELOAD:
                importlib.import_module(name)
            import pkgutil

            import labkit

            for info in pkgutil.walk_packages(labkit.__path__, "labkit."):
                if info.name.rsplit(".", 1)[-1] != "__main__":
                    importlib.import_module(info.name)
            # numba's compiled control law, loaded once for every kernel: the first load of compiled code in
            # a process starts LLVM, 0.2 s in each chapter that replays a run or runs the virtual rig (the
            # rig's own kernel then loads in milliseconds)
            from labkit.law import load_compiled

            load_compiled()
        finally:
            warnings.showwarning = show
        early = [m for m in KERNEL_IMPORTS if m in sys.modules]
        if caught:
            self.refusal = f"an import warned: {caught[0]}"
        elif early:
            self.refusal = f"{early[0]} was imported before the kernel"
        elif getattr(getattr(sys.modules.get("zmq"), "Context", None), "_instance", None) is not None:
            self.refusal = "the imports made a ZMQ context"
        elif _threads() != 1 or threading.active_count() != 1:
            self.refusal = f"the imports left {_threads()} threads running"
        self.env = _kernel_env(dict(os.environ))
        print(f"warm kernels: imported {len(sys.modules)} modules in {time.perf_counter() - t0:.1f} s"
              + (f"; refusing to fork: {self.refusal}" if self.refusal else ""), file=sys.stderr, flush=True)

    def serve(self) -> None:
        signal.signal(signal.SIGCHLD, lambda *_: None)  # a handler, so that the wake-up fd hears it
        signal.set_wakeup_fd(self.wake_w, warn_on_full_buffer=False)
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
        try:
            while True:
                conns = [c for c in self.kernels.values() if c is not None]
                ready, _, _ = select.select([self.listener, self.wake_r, *conns], [], [], 1.0)
                if os.getppid() != self.parent:  # its starter died without stopping it (killed, say)
                    return
                if self.wake_r in ready:
                    os.read(self.wake_r, 4096)
                self._reap()
                for pid, conn in list(self.kernels.items()):
                    if conn is not None and conn in ready and not conn.recv(1):  # its launcher is gone:
                        conn.close()
                        self.kernels[pid] = None
                        _kill(pid)  # so is the kernel
                if self.listener in ready:
                    conn, _ = self.listener.accept()
                    self._launch(conn)
        finally:
            for pid in list(self.kernels):
                _kill(pid)
            with contextlib.suppress(OSError):
                os.unlink(self.path)

    def _reap(self) -> None:
        while self.kernels:
            try:
                pid, status, usage = os.wait4(-1, os.WNOHANG)
            except ChildProcessError:
                return
            if pid == 0:
                return
            print(f"warm kernels: kernel {pid} ended after {usage.ru_utime + usage.ru_stime:.1f} s of CPU",
                  file=sys.stderr, flush=True)
            conn = self.kernels.pop(pid, None)
            if conn is not None:
                with contextlib.suppress(OSError):
                    conn.sendall(json.dumps({"exit": os.waitstatus_to_exitcode(status)}).encode() + b"\n")
                conn.close()

    def _launch(self, conn: socket.socket) -> None:
        """Read one launch, fork its kernel (or refuse), answer with the kernel's pid."""
        fds: list[int] = []
        try:
            conn.settimeout(10)
            message, fds = _receive(conn)
            launch = json.loads(message)
            reason = self.refusal or self._unlike(launch)
            if reason:
                conn.sendall(json.dumps({"cold": reason}).encode() + b"\n")
                conn.close()
                return
            pid = self._fork(launch, fds, conn)
            conn.sendall(json.dumps({"pid": pid}).encode() + b"\n")
            conn.settimeout(None)
            self.kernels[pid] = conn
        except (OSError, ValueError) as exc:
            print(f"warm kernels: a launch failed: {exc}", file=sys.stderr, flush=True)
            conn.close()
        finally:
            for fd in fds:
                os.close(fd)

    def _unlike(self, launch: dict[str, Any]) -> str | None:
        """Why this launch is not one of the kernels the server is like (None: it is)."""
        cmd = launch.get("cmd") or []
        if cmd[:3] != [sys.executable, "-m", LAUNCHER]:
            return f"the kernel's command is not {sys.executable} -m {LAUNCHER}: {cmd[:3]}"
        env = _kernel_env(launch.get("env") or {})
        if env != self.env:
            keys = sorted(k for k in env.keys() | self.env.keys() if env.get(k) != self.env.get(k))
            return (f"the kernel's environment differs from the server's in {', '.join(keys)}"
                    f" ({', '.join(f'{k}={env.get(k)!r}, not {self.env.get(k)!r}' for k in keys[:3])})")
        return None

    def _fork(self, launch: dict[str, Any], fds: list[int], conn: socket.socket) -> int:
        if _threads() != 1:  # never fork a process that has another thread
            raise OSError(f"the server has {_threads()} threads")
        sync_r, sync_w = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # the kernel
            code = 1
            try:
                os.setsid()  # its own process group, as jupyter_client starts a kernel
                os.close(sync_r)
                os.write(sync_w, b"1")
                os.close(sync_w)
                code = self._become_kernel(launch, fds, conn)
            except BaseException:  # noqa: BLE001 - whatever happens, the child never returns into the server
                traceback.print_exc()
            finally:
                os._exit(code)
        os.close(sync_w)
        os.read(sync_r, 1)  # the child has its own session: signals to its group reach it
        os.close(sync_r)
        return pid

    def _become_kernel(self, launch: dict[str, Any], fds: list[int], conn: socket.socket) -> int:
        """In the child: the launch's stdio, folder, environment and arguments; then ipykernel's launcher."""
        signal.set_wakeup_fd(-1)
        for sig in (signal.SIGCHLD, signal.SIGTERM):
            signal.signal(sig, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        for s in (self.listener, conn, *self.kernels.values()):
            if s is not None:
                s.close()
        for fd in (self.wake_r, self.wake_w):
            os.close(fd)
        null = os.open(os.devnull, os.O_RDONLY)  # jupyter_client gives a kernel a closed pipe: end of file too
        os.dup2(null, 0)
        os.close(null)
        os.dup2(fds[0], 1)
        os.dup2(fds[1], 2)
        for fd in fds:
            os.close(fd)
        fds.clear()
        os.chdir(launch["cwd"] or os.getcwd())
        os.environ.clear()
        os.environ.update(launch["env"])
        if "numpy.random" in sys.modules:
            sys.modules["numpy.random"].seed()  # a fresh seed of its own, as a new process draws
        sys.argv = [LAUNCHER, *launch["cmd"][3:]]
        sys.orig_argv = list(launch["cmd"])
        import atexit
        import runpy

        code = 0
        try:
            runpy.run_module(LAUNCHER, run_name="__main__", alter_sys=True)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        finally:
            atexit._run_exitfuncs()
            for stream in (sys.stdout, sys.stderr):
                with contextlib.suppress(Exception):
                    stream.flush()
        return code


def _kill(pid: int) -> None:
    with contextlib.suppress(OSError):
        os.killpg(pid, signal.SIGKILL)
    with contextlib.suppress(OSError):
        os.kill(pid, signal.SIGKILL)


def _receive(conn: socket.socket) -> tuple[bytes, list[int]]:
    """One line and the file descriptors sent with it."""
    data, fds, _, _ = socket.recv_fds(conn, 1 << 20, 4)
    while not data.endswith(b"\n"):
        more = conn.recv(1 << 20)
        if not more:
            raise OSError("the launch was cut short")
        data += more
    return data, list(fds)


def serve(path: str) -> None:
    """The fork server's main: listen at ``path``, import, fork kernels until terminated.

    Terminated, it kills its kernels and ends at once (``os._exit``): tearing down the 2,000
    modules it imported would take a third of a second at the end of every build, for nothing.
    """
    server = _Server(path)
    code = 1
    try:
        server.preload()
        server.serve()
    except SystemExit as exc:  # SIGTERM, after serve's own cleanup
        code = exc.code if isinstance(exc.code, int) else 0
    except BaseException:  # noqa: BLE001 - said in the build's log; the launches then start cold kernels
        traceback.print_exc()
    finally:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(code)


# ----------------------------------------------------------------------------- the launching side


class ForkedKernel:
    """A kernel the fork server started, with the part of :class:`subprocess.Popen` a provisioner uses."""

    stdin = stdout = stderr = None

    def __init__(self, conn: socket.socket, pid: int) -> None:
        self.conn = conn
        self.pid = pid
        self.returncode: int | None = None

    def _read_exit(self, timeout: float | None) -> None:
        ready, _, _ = select.select([self.conn], [], [], timeout)
        if not ready:
            return
        data = b""
        while not data.endswith(b"\n"):
            more = self.conn.recv(4096)
            if not more:
                break
            data += more
        try:
            self.returncode = int(json.loads(data)["exit"])
        except (ValueError, KeyError, TypeError):
            self.returncode = -signal.SIGKILL  # the server is gone, and it took its kernels with it
        self.conn.close()

    def poll(self) -> int | None:
        if self.returncode is None:
            self._read_exit(0)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        if self.returncode is None:
            self._read_exit(timeout)
            if self.returncode is None:
                raise subprocess.TimeoutExpired(f"kernel {self.pid}", timeout or 0)
        return self.returncode

    def send_signal(self, signum: int) -> None:
        if self.poll() is None:
            os.kill(self.pid, signum)

    def terminate(self) -> None:
        self.send_signal(signal.SIGTERM)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)


def fork_kernel(cmd: list[str], env: dict[str, str], cwd: str | None, path: str | None = None) -> ForkedKernel | str:
    """Ask the fork server at ``path`` (default: the one :class:`WarmKernels` runs) for a kernel.

    Returns
    -------
    ForkedKernel or str
        The kernel, or why there is none (the caller starts a cold one).
    """
    path = path or _socket_path
    if not path:
        return "no fork server"
    conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        conn.connect(path)
        message = json.dumps({"cmd": cmd, "env": env, "cwd": cwd}).encode() + b"\n"
        socket.send_fds(conn, [message], [1, 2])  # the kernel's stdout and stderr: this process's, as Popen's
        data = b""
        while not data.endswith(b"\n"):
            more = conn.recv(4096)
            if not more:
                raise OSError("the fork server closed the connection")
            data += more
        answer = json.loads(data)
    except (OSError, ValueError) as exc:
        conn.close()
        return f"the fork server did not answer ({exc})"
    if "pid" not in answer:
        conn.close()
        return str(answer.get("cold", answer))
    return ForkedKernel(conn, int(answer["pid"]))


def _provisioner_class():
    from jupyter_client.provisioning import LocalProvisioner

    class WarmProvisioner(LocalProvisioner):
        """jupyter_client's local provisioner, launching through the fork server when it can."""

        warm: bool = False
        cold: str = ""  # why the kernel started cold

        async def launch_kernel(self, cmd: list[str], **kwargs: Any):
            env = dict(kwargs.get("env") or os.environ)
            env["JPY_PARENT_PID"] = str(os.getpid())  # as jupyter_client's launcher sets it
            cwd = kwargs.get("cwd")
            if any(kwargs.get(k) is not None for k in ("stdin", "stdout", "stderr")) or kwargs.get("independent"):
                kernel = "the launch redirects the kernel's stdio or makes it independent"
            else:
                kernel = fork_kernel([os.path.expanduser(s) for s in cmd], env, str(cwd) if cwd else None)
            if isinstance(kernel, str):  # said in the build's log, where the kernels' own lines go
                self.cold = kernel
                if _socket_path:
                    print(f"warm kernels: a cold kernel, since {kernel}", file=sys.stderr, flush=True)
                return await super().launch_kernel(cmd, **kwargs)
            self.warm = True
            self.process = kernel
            self.pid = self.pgid = kernel.pid
            self.cwd = cwd or Path.cwd()
            return self.connection_info

        async def kill(self, restart: bool = False) -> None:
            """Kill the kernel and wait (at most 1 s) for the server to report its end.

            jupyter_client then finds it dead at its first look, instead of sleeping 0.1 s
            between looks (once per chapter)."""
            await super().kill(restart)
            if self.warm and isinstance(self.process, ForkedKernel):
                for _ in range(200):
                    if self.process.poll() is not None:
                        return
                    await asyncio.sleep(0.005)

    return WarmProvisioner


def __getattr__(name: str):  # WarmProvisioner, made on first use (jupyter_client is imported only then)
    if name == "WarmProvisioner":
        globals()["WarmProvisioner"] = cls = _provisioner_class()
        return cls
    raise AttributeError(name)


def use(enabled: bool = True) -> None:
    """Make :class:`WarmProvisioner` the default provisioner of this process (and of those it forks)."""
    from importlib.metadata import EntryPoint

    from jupyter_client.provisioning import KernelProvisionerFactory

    factory = KernelProvisionerFactory.instance()
    factory.provisioners[NAME] = EntryPoint(NAME, f"{__name__}:WarmProvisioner", KernelProvisionerFactory.GROUP_NAME)
    factory.default_provisioner_name = NAME if enabled else "local-provisioner"


class WarmKernels:
    """The fork server, running while the ``with`` block runs; kernels of this process start warm.

    Parameters
    ----------
    log : file, optional
        Where the server writes (its stdout and stderr; default: this process's).
    """

    def __init__(self, log=None) -> None:
        self.log = log
        self.process: subprocess.Popen | None = None
        self.folder: str | None = None

    def __enter__(self) -> WarmKernels:
        for key, value in ONE_THREAD.items():
            os.environ.setdefault(key, value)  # here, so that the kernels' environment is the server's
        self.folder = tempfile.mkdtemp(prefix="labkit-warm-")
        path = os.path.join(self.folder, "fork.sock")
        code = ("import sys; del sys.path[0]; import importlib.util as u;"
                f" s = u.spec_from_file_location('_labkit_warm_kernels', {str(Path(__file__).resolve())!r});"
                " m = u.module_from_spec(s); sys.modules[s.name] = m; s.loader.exec_module(m); m.serve(sys.argv[1])")
        # os.environ, as a kernel's launch passes it (a C library may have set variables of the process
        # that os.environ does not show: readline sets COLUMNS and LINES)
        self.process = subprocess.Popen([sys.executable, "-c", code, path], stdin=subprocess.DEVNULL,
                                        stdout=self.log, stderr=self.log, cwd=self.folder, env=dict(os.environ))
        deadline = time.monotonic() + 30
        while not os.path.exists(path) and self.process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)  # it listens first, then imports (launches wait meanwhile)
        global _socket_path
        _socket_path = path
        use(True)
        return self

    def __exit__(self, *exc) -> None:
        global _socket_path
        use(False)
        _socket_path = None
        if self.process is not None:
            self.process.terminate()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.folder:
            import shutil

            shutil.rmtree(self.folder, ignore_errors=True)
