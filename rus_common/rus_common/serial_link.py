"""A device on a serial link, and its emulator on a pty: the plumbing the serial drivers share
(the Sonologger IMU board, the PX6D F/T sensor). ROS-free; each driver keeps its own frame
format, emulated device behaviour and transport registry.

- :class:`TransportError`, :class:`Transport`: the byte-transport interface. A transport is
  opened, read with a timeout, written and closed, repeatedly (the nodes re-open after an
  unplug); :meth:`Transport.read` returns ``b''`` when nothing arrived in time, ``read`` and
  ``write`` raise :class:`TransportError` when the link is gone (I/O error, hang-up, device
  removed).
- :class:`SerialPort`: pyserial on a device path (a tty, a udev ``/dev/serial/by-id/...``
  link, a pty slave), 8N1, no flow control, exclusive.
- :class:`PtyDevice`: the base of a device emulator on a pty: a stable symlink to the pty slave
  (as udev gives a USB device a stable name), :meth:`PtyDevice.unplug` (the pty closes, reads
  fail, the link disappears) and :meth:`PtyDevice.replug` (a new pty behind the same link, the
  device powers up again). Subclasses write the device's behaviour (``_run``, ``_power_up``).
- :class:`PtyEmulatorTransport`: an in-process emulator read through a :class:`SerialPort`, so
  the real pyserial path runs.
- :class:`ResyncingParser`: the base of a streaming frame parser: the byte buffer, the hunt for
  the sync bytes and the count of every byte skipped.
- :class:`TransportReader`: the driver node's reader-thread loop: open with back-off (a
  :class:`rus_common.link.LinkMonitor`), read, hand the bytes on, end the session on a
  :class:`TransportError`, an internal error or a data timeout.
- :func:`add_replug_arguments`, :func:`serve`: the emulator console scripts' unplug-every loop.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import shutil
import sys
import tempfile
import threading
import time
import tty
from collections.abc import Callable
from typing import Self


class TransportError(OSError):
    """The link failed (open refused, device gone, I/O error)."""


class Transport:
    """The interface. ``open`` / ``read`` / ``write`` / ``close`` may be called again after a
    failure; ``shutdown`` releases everything for good."""

    name = ''

    def open(self) -> None:
        raise NotImplementedError

    def read(self, timeout_s: float) -> bytes:
        raise NotImplementedError

    def write(self, data: bytes) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        return self.name

    def identity(self) -> object | None:
        """What names the device instance of the last successful open; a different value at a
        later open means the device was replaced (unplugged and plugged back, re-enumerated,
        powered up again). None: unknown."""
        return None

    def shutdown(self) -> None:
        self.close()


class SerialPort(Transport):
    """pyserial, 8N1, no flow control, exclusive (flock) so two readers cannot split the stream.
    Input that queued while nobody read (stale samples) is flushed at every open.
    ``timeout_s``: the port's read timeout until the first :meth:`read` sets its own;
    ``write_timeout_s``: None blocks until written (pyserial's default)."""

    def __init__(self, device: str, baudrate: int, timeout_s: float = 0.05,
                 write_timeout_s: float | None = None) -> None:
        self.device = device
        self.baudrate = baudrate
        self.timeout_s = timeout_s
        self.write_timeout_s = write_timeout_s
        self._port = None
        self._identity: tuple[int, int, int] | None = None

    def open(self) -> None:
        import serial

        self.close()
        try:
            port = serial.Serial(self.device, self.baudrate, timeout=self.timeout_s,
                                 write_timeout=self.write_timeout_s, exclusive=True)
            port.reset_input_buffer()
            st = os.stat(self.device)         # through a by-id or emulator link to the node
        except (serial.SerialException, OSError, ValueError) as exc:
            raise TransportError(f'{self.device}: {exc}') from exc
        self._port = port
        # A re-enumerated USB device (or a new pty) is a new device node: udev / devpts create
        # it afresh, so its inode change time differs even where its number is reused.
        self._identity = (st.st_rdev, st.st_ino, st.st_ctime_ns)

    def identity(self) -> tuple[int, int, int] | None:
        return self._identity

    def _open_port(self):
        if self._port is None:
            raise TransportError(f'{self.device}: not open')
        return self._port

    def read(self, timeout_s: float) -> bytes:
        import serial

        port = self._open_port()
        try:
            port.timeout = timeout_s
            return port.read(max(1, port.in_waiting))
        except (serial.SerialException, OSError) as exc:
            raise TransportError(f'{self.device}: {exc}') from exc

    def write(self, data: bytes) -> None:
        import serial

        port = self._open_port()
        try:
            port.write(data)
        except (serial.SerialException, OSError) as exc:
            raise TransportError(f'{self.device}: {exc}') from exc

    def close(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except OSError:
                pass             # closing a port whose device vanished

    def describe(self) -> str:
        return f'serial {self.device} @ {self.baudrate} baud'


class PtyDevice:
    """A device on a pty. ``start()`` / ``stop()``; ``unplug()`` / ``replug()``, thread-safe.

    ``link_path``: the stable symlink ('' = ``link_name`` in a fresh temporary directory named
    ``temp_prefix...``, removed by :meth:`stop`). Subclasses set ``link_name``, ``temp_prefix``
    and ``thread_name``, write the device thread's loop :meth:`_run` (until ``self._stop`` is
    set; the pty master is ``self._master``, non-blocking, None while unplugged; hold
    ``self._lock`` to use it) and :meth:`_power_up` (the device's state at a replug, called with
    the lock held)."""

    link_name = 'ttyPTY0'
    temp_prefix = 'pty-'
    thread_name = 'pty_device'

    def __init__(self, link_path: str = '') -> None:
        self._own_dir = None
        if link_path:
            self.link_path = link_path
        else:
            self._own_dir = tempfile.mkdtemp(prefix=self.temp_prefix)
            self.link_path = os.path.join(self._own_dir, self.link_name)
        self.slave_path = ''
        self.power_ups = 0
        self._lock = threading.Lock()
        self._master: int | None = None
        self._slave: int | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    @property
    def plugged(self) -> bool:
        return self._master is not None

    def start(self) -> Self:
        if self.running:
            return self
        self._stop.clear()
        self.replug()
        self._thread = threading.Thread(target=self._run, name=self.thread_name, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
            self._thread = None
        self.unplug()
        if self._own_dir is not None:
            shutil.rmtree(self._own_dir, ignore_errors=True)
            self._own_dir = None

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def unplug(self) -> None:
        """Close the pty: reads on the slave fail, the link path disappears."""
        with self._lock:
            with contextlib.suppress(FileNotFoundError):
                if os.path.islink(self.link_path):
                    os.unlink(self.link_path)
            for fd in (self._master, self._slave):
                if fd is not None:
                    with contextlib.suppress(OSError):
                        os.close(fd)
            self._master = self._slave = None

    def replug(self) -> None:
        """A new pty behind the same link; the device powers up again (:meth:`_power_up`)."""
        self.unplug()
        master, slave = os.openpty()
        tty.setraw(slave)               # no line discipline: bytes pass as they are
        os.set_blocking(master, False)
        path = os.ttyname(slave)
        tmp = f'{self.link_path}.{os.getpid()}.tmp'
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        os.symlink(path, tmp)
        os.replace(tmp, self.link_path)
        with self._lock:
            self._master, self._slave, self.slave_path = master, slave, path
            self._power_up()
            self.power_ups += 1

    def _power_up(self) -> None:
        """The device's state after a power-up (the lock is held)."""

    def _run(self) -> None:
        raise NotImplementedError


class PtyEmulatorTransport(Transport):
    """An in-process emulator on a pty, read (and written) through ``serial``, a transport on
    the emulator's link path. ``emulator`` is exposed for tests and fault injection."""

    def __init__(self, emulator: PtyDevice, serial: Transport) -> None:
        self.emulator = emulator
        self._serial = serial

    def open(self) -> None:
        if not self.emulator.running:
            self.emulator.start()
        self._serial.open()

    def read(self, timeout_s: float) -> bytes:
        return self._serial.read(timeout_s)

    def write(self, data: bytes) -> None:
        self._serial.write(data)

    def close(self) -> None:
        self._serial.close()

    def describe(self) -> str:
        return f'pty emulator {self.emulator.link_path}'

    def identity(self) -> object | None:
        return self._serial.identity()

    def shutdown(self) -> None:
        self._serial.close()
        self.emulator.stop()


class ResyncingParser:
    """The base of a streaming, resynchronising frame parser (one that never raises on input).

    Subclasses set ``sync`` (the frame's first bytes) and ``stats_type`` (a dataclass with at
    least ``resyncs`` and ``discarded_bytes`` counters) and write ``feed``, using
    :meth:`_hunt` to find the next candidate, :meth:`_skip` to reject bytes and :meth:`_took` to
    consume an intact frame."""

    sync = b''
    stats_type: type = object

    def __init__(self) -> None:
        self.stats = self.stats_type()
        self._buf = bytearray()
        self._skipping = False              # inside a run of skipped bytes (one resync per run)

    @property
    def pending_bytes(self) -> int:
        """Bytes held back, waiting for the rest of a frame."""
        return len(self._buf)

    def reset_stats(self) -> None:
        self.stats = self.stats_type()

    def _skip(self, n: int) -> None:
        if n <= 0:
            return
        if not self._skipping:
            self.stats.resyncs += 1
            self._skipping = True
        self.stats.discarded_bytes += n
        del self._buf[:n]

    def _hunt(self) -> bool:
        """Skip to the next sync; False when the buffer holds none."""
        buf, sync = self._buf, self.sync
        i = buf.find(sync)
        if i < 0:
            # Keep a trailing first sync byte: its partner may be in the next chunk.
            self._skip(len(buf) - 1 if buf.endswith(sync[:1]) else len(buf))
            return False
        self._skip(i)
        return True

    def _took(self, n: int) -> None:
        """The first ``n`` bytes were an intact frame: consume them, the resync run ends."""
        del self._buf[:n]
        self._skipping = False


class TransportReader:
    """Mixin of a driver node: :meth:`_reader_loop` is its reader thread, which owns
    ``self.transport``. While ``self.link`` (a :class:`rus_common.link.LinkMonitor`) is closed
    it re-opens the transport when the back-off allows (then :meth:`_start_session`, then the
    ``opened`` event); while open it calls :meth:`_before_read`, reads for ``read_timeout_s``
    and hands what arrived (``b''`` too) to :meth:`_on_read`. A :class:`TransportError`, any
    other exception from :meth:`_on_read` (counted in ``internal_errors``; the thread lives on)
    or ``params.data_timeout_s`` without :meth:`LinkMonitor.data` ends the session:
    :meth:`_lose`, which closes the transport and reports ``link.lost``. Its ``device_gone``
    says whether the device itself failed (a read or write error, the node vanished) or only
    its data stopped (a timeout, or an internal error here) with the device still there; a
    failed re-open calls :meth:`_open_failed`.

    The host provides ``transport``, ``link``, ``params`` (``reconnect_max_s``,
    ``data_timeout_s``), ``_stop`` (a :class:`threading.Event`), ``_log`` (a logger taking
    ``throttle_duration_sec``), ``internal_errors``, and the hooks :meth:`_lose` and
    :meth:`_link_event`. ``log_prefix`` starts its log lines; ``sample_noun`` names what the
    data timeout waited for. No ROS is imported here: a ROS node's ``context`` is only asked
    whether it is still ok (:meth:`_shutting_down`)."""

    read_timeout_s = 0.02
    log_prefix = ''
    sample_noun = 'sample'

    def _start_session(self) -> None:
        """After a successful open (may write to the transport; a TransportError fails the
        open)."""

    def _before_read(self, now_ns: int) -> None:
        """Before each read (may write to the transport)."""

    def _on_read(self, data: bytes, t_recv_ns: int) -> None:
        raise NotImplementedError

    def _lose(self, why: str, device_gone: bool) -> None:
        raise NotImplementedError

    def _open_failed(self) -> None:
        """A re-open failed: the device is not there (now)."""

    def _link_event(self, event: str | None) -> None:
        raise NotImplementedError

    def _shutting_down(self) -> bool:
        context = getattr(self, 'context', None)
        return context is not None and not context.ok()

    def _reader_loop(self) -> None:
        link, transport = self.link, self.transport
        while not self._stop.is_set():
            now = time.monotonic_ns()
            if not link.is_open:
                if not link.should_open(now):
                    self._stop.wait(0.01)
                    continue
                try:
                    transport.open()
                    self._start_session()
                except TransportError as exc:
                    transport.close()
                    link.open_failed(now, str(exc))
                    self._open_failed()
                    self._log.warn(f'{self.log_prefix}cannot open {transport.describe()}: {exc}; '
                                   f'retrying every <= {self.params.reconnect_max_s:g} s',
                                   throttle_duration_sec=5.0)
                    continue
                self._link_event(link.opened(now))
                continue
            try:
                self._before_read(now)
                data = transport.read(self.read_timeout_s)
            except TransportError as exc:
                self._lose(str(exc), device_gone=True)
                continue
            t_recv = time.monotonic_ns()
            try:
                self._on_read(data, t_recv)
            except TransportError as exc:
                self._lose(str(exc), device_gone=True)
                continue
            except Exception as exc:  # contained here: the reader thread must live on
                if self._stop.is_set() or self._shutting_down():
                    return                      # shutting down under the thread
                self.internal_errors += 1
                self._log.error(f'{self.log_prefix}{type(exc).__name__}: {exc}; session '
                                'restarted', throttle_duration_sec=1.0)
                self._lose(f'internal error: {exc}', device_gone=False)
                continue
            if link.timed_out(t_recv):
                self._lose(f'no valid {self.sample_noun} for {self.params.data_timeout_s:g} s',
                           device_gone=False)


def add_replug_arguments(ap: argparse.ArgumentParser) -> None:
    """The emulator scripts' ``--unplug-every``, ``--down-for`` and ``--duration``."""
    ap.add_argument('--unplug-every', type=float, default=0.0, metavar='S',
                    help='unplug every S seconds (0 = never)')
    ap.add_argument('--down-for', type=float, default=1.0, metavar='S',
                    help='stay unplugged this long')
    ap.add_argument('--duration', type=float, default=0.0, help='exit after S seconds (0 = run)')


def serve(emu: PtyDevice, args: argparse.Namespace, banner: Callable[[], str]) -> None:
    """An emulator console script's run: start ``emu``, print its link path (stdout) and
    ``banner()`` (stderr), run until ``args.duration`` (or Ctrl-C), unplugging it every
    ``args.unplug_every`` seconds for ``args.down_for``; then stop it and print what its
    ``faults`` injected."""
    emu.start()
    print(emu.link_path, flush=True)
    print(banner(), file=sys.stderr, flush=True)
    t0 = time.monotonic()
    next_unplug = t0 + args.unplug_every if args.unplug_every > 0 else math.inf
    try:
        while not args.duration or time.monotonic() - t0 < args.duration:
            time.sleep(0.05)
            if time.monotonic() >= next_unplug:
                emu.unplug()
                print('# unplugged', file=sys.stderr, flush=True)
                time.sleep(args.down_for)
                emu.replug()
                print(f'# replugged: {emu.slave_path}', file=sys.stderr, flush=True)
                next_unplug = time.monotonic() + args.unplug_every
    except KeyboardInterrupt:
        pass
    finally:
        emu.stop()
        injected = getattr(getattr(emu, 'faults', None), 'injected', None)
        if injected:
            print(f'# injected {injected}', file=sys.stderr)
