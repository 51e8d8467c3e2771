#!/usr/bin/python3
"""Drives one boot of the emulated board: starts qemu-system-aarch64, reads the serial console,
answers the guest's @@TRIGGER-WAIT lines with QMP system_powerdown (QEMU's virt board then pulses
PL061 line 3), collects @@RESULT, @@METRIC and @@FILE lines, and stops the board on @@DONE or on a
timeout. Writes a JSON report; exit 0 when the board ran to @@DONE 0 with every step passed.

Console protocol (guest lines, see guest/init and guest/lib.sh):
  @@BOOTED <uptime_s>            /init started
  @@STEP <name>                  a step starts
  @@RESULT <name> pass|fail ...  a step ended
  @@METRIC <key>=<value>         a measurement (numbers are collected into lists)
  @@TRIGGER-WAIT <n>             the guest waits for trigger n
  @@TRIGGER-STORM <hz> <s>       a storm: rising edges on the trigger line at <hz> for <s> seconds,
                                 driven through QEMU's qtest socket straight into the PL061's
                                 input (system_powerdown cannot pulse faster than ~100 ms)
  @@CAMERA <command>             a command for the host's USB camera (--camera-control: show
                                 NAME, unplug, plug), answered before the next line is read, so
                                 a trigger asked for after it sees the camera's new state
  @@EVENT <name>                 a moment of the run: its time from qemu's start is reported
  @@FILE <name> <line>           one line of a file sent to the host
  @@FILE-END <name> <bytes>      the file is complete (the host checks the size)
  @@DONE <rc>                    the stage ended; the guest powers off
Only the Python standard library is used.
"""

import argparse
import json
import os
import select
import signal
import socket
import subprocess
import sys
import time


# Shortest time between two triggers: QEMU's virt board pulses PL061 line 3 for ~100 ms.
MIN_TRIGGER_GAP_S = 0.3
# The PL061 input line syclopd's trigger watches (the one QEMU's gpio-key drives).
TRIGGER_LINE = 3


class BoardError(Exception):
    """A failure of the board run, with the message to print."""


class Qmp:
    """A minimal QMP client on a Unix socket: capabilities negotiation, then commands."""

    def __init__(self, path, deadline):
        self.sock = None
        while True:
            try:
                s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                s.connect(path)
                self.sock = s
                break
            except OSError:
                s.close()
                if time.monotonic() > deadline:
                    raise BoardError(f"QMP socket {path} did not come up")
                time.sleep(0.05)
        self.sock.settimeout(10)
        self.buf = b""
        self._read()  # greeting
        self.execute("qmp_capabilities")

    def _read(self):
        while b"\n" not in self.buf:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise BoardError("QMP connection closed")
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return json.loads(line)

    def execute(self, command):
        return self.execute_args(command)

    def execute_args(self, command, **arguments):
        message = {"execute": command}
        if arguments:
            message["arguments"] = arguments
        self.sock.sendall(json.dumps(message).encode() + b"\n")
        while True:  # skip asynchronous events until the reply
            msg = self._read()
            if "return" in msg:
                return msg["return"]
            if "error" in msg:
                raise BoardError(f"QMP {command}: {msg['error'].get('desc', msg['error'])}")

    def close(self):
        if self.sock:
            self.sock.close()


class Qtest:
    """QEMU's qtest protocol beside a running TCG guest: only set_irq_in, to drive one GPIO input
    of a device directly (a storm of edges far faster than the gpio-key's 100 ms pulses)."""

    def __init__(self, path, device):
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.sock.connect(path)
        self.sock.settimeout(10)
        self.file = self.sock.makefile("rwb", buffering=0)
        self.device = device

    def set_line(self, line, level):
        self.file.write(f"set_irq_in {self.device} unnamed-gpio-in {line} {level}\n".encode())
        reply = self.file.readline()
        if not reply.startswith(b"OK"):
            raise BoardError(f"qtest set_irq_in {self.device} {line}: {reply.strip().decode()}")

    def storm(self, line, hz, seconds):
        """Rising edges at `hz` for `seconds` (each a half-period pulse); returns the count."""
        period = 1.0 / hz
        start = time.monotonic()
        edges = 0
        while edges < round(hz * seconds):
            self.set_line(line, 1)
            edges += 1
            time.sleep(max(0.0, start + (edges - 0.5) * period - time.monotonic()))
            self.set_line(line, 0)
            time.sleep(max(0.0, start + edges * period - time.monotonic()))
        return edges, time.monotonic() - start

    def close(self):
        self.file.close()
        self.sock.close()


class CameraControl:
    """The control socket of probes/usbredir_camera: one command line, one answer line."""

    TIMEOUT_S = 30

    def __init__(self, path):
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.sock.settimeout(self.TIMEOUT_S)
        try:
            self.sock.connect(path)
        except OSError as e:
            raise BoardError(f"camera control {path}: {e}")
        self.buf = b""

    def command(self, line):
        try:
            self.sock.sendall(line.encode() + b"\n")
            while b"\n" not in self.buf:
                data = self.sock.recv(4096)
                if not data:
                    raise BoardError(f"camera control: closed while answering '{line}'")
                self.buf += data
        except socket.timeout:
            raise BoardError(f"camera control: no answer to '{line}' in {self.TIMEOUT_S} s")
        answer, self.buf = self.buf.split(b"\n", 1)
        answer = answer.decode(errors="replace")
        if not answer.startswith("ok"):
            raise BoardError(f"camera control: '{line}': {answer}")
        return answer

    def close(self):
        self.sock.close()


def find_device(qmp, type_name):
    """The QOM path of the board's one device of `type_name` (QEMU numbers them as it builds)."""
    for entry in qmp.execute_args("qom-list", path="/machine/unattached"):
        if entry["type"] == f"child<{type_name}>":
            return "/machine/unattached/" + entry["name"]
    raise BoardError(f"the board has no {type_name} device")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kernel", required=True)
    ap.add_argument("--initrd", required=True)
    ap.add_argument("--stage", required=True, help="guest stage: runs /board/STAGE.sh")
    ap.add_argument("--work", required=True, help="folder for the console log, files, QMP socket")
    ap.add_argument("--expect-steps", default="", help="comma-separated steps that must pass")
    ap.add_argument("--expect-triggers", type=int, default=0)
    ap.add_argument("--boot-timeout", type=float, default=60)
    ap.add_argument("--timeout", type=float, default=240, help="whole run, seconds")
    ap.add_argument("--smp", type=int, default=2)
    ap.add_argument("--memory", default="512M")
    ap.add_argument("--qemu-arg", action="append", default=[],
                    help="one more qemu argument (repeatable), e.g. a device and its chardev")
    ap.add_argument("--camera-control", help="the control socket of probes/usbredir_camera")
    args = ap.parse_args()

    os.makedirs(args.work, exist_ok=True)
    qmp_path = os.path.join(args.work, "qmp.sock")
    qtest_path = os.path.join(args.work, "qtest.sock")
    for path in (qmp_path, qtest_path):
        if os.path.exists(path):
            os.unlink(path)
    console_path = os.path.join(args.work, "console.log")
    cmd = [
        "qemu-system-aarch64", "-M", "virt", "-cpu", "cortex-a72", "-smp", str(args.smp),
        "-m", args.memory, "-nodefaults", "-no-user-config", "-display", "none",
        "-serial", "stdio", "-no-reboot", "-kernel", args.kernel, "-initrd", args.initrd,
        "-append", f"console=ttyAMA0 rdinit=/init quiet loglevel=3 panic=-1 "
                   f"syclop.stage={args.stage}",
        "-qmp", f"unix:{qmp_path},server=on,wait=off",
        "-qtest", f"unix:{qtest_path},server=on,wait=off", "-qtest-log", "/dev/null",
        "-accel", "tcg",
    ] + args.qemu_arg
    report = {"stage": args.stage, "results": {}, "metrics": {}, "files": {}, "triggers": 0,
              "events_s": {}}
    start = time.monotonic()
    deadline = start + args.timeout
    # qemu stays in this process group, so that a timeout(1) or ctest killing the group ends it
    # too; SIGTERM to this script alone still runs the clean-up below.
    qemu = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)

    def on_term(signum, _frame):
        raise BoardError(f"stopped by signal {signum}")

    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGINT, on_term)
    qmp = None
    qtest = None
    camera = None
    last_trigger = -MIN_TRIGGER_GAP_S
    files = {}
    done_rc = None
    tail = []
    error = None
    try:
        with open(console_path, "w", encoding="utf-8", errors="replace") as console:
            pending = b""
            while done_rc is None:
                now = time.monotonic()
                if "boot_s" not in report and now - start > args.boot_timeout:
                    raise BoardError(f"no @@BOOTED within {args.boot_timeout:.0f} s")
                if now > deadline:
                    raise BoardError(f"timed out after {args.timeout:.0f} s")
                ready, _, _ = select.select([qemu.stdout], [], [], 0.5)
                if not ready:
                    if qemu.poll() is not None:
                        raise BoardError(f"qemu exited with {qemu.returncode} before @@DONE")
                    continue
                chunk = os.read(qemu.stdout.fileno(), 65536)
                if not chunk:
                    qemu.wait(timeout=10)
                    raise BoardError(f"qemu exited with {qemu.returncode} before @@DONE")
                pending += chunk
                while b"\n" in pending:
                    raw, pending = pending.split(b"\n", 1)
                    line = raw.decode("utf-8", errors="replace").rstrip("\r")
                    console.write(line + "\n")
                    console.flush()
                    tail = (tail + [line])[-40:]
                    if not line.startswith("@@"):
                        if "Kernel panic" in line:
                            raise BoardError(f"guest kernel panic: {line}")
                        continue
                    word, _, rest = line[2:].partition(" ")
                    if word == "BOOTED":
                        report["boot_s"] = round(time.monotonic() - start, 2)
                        report["guest_uptime_at_init_s"] = float(rest)
                        qmp = Qmp(qmp_path, time.monotonic() + 5)
                    elif word == "STEP":
                        print(f"board: step {rest}", flush=True)
                    elif word == "RESULT":
                        name, _, verdict = rest.partition(" ")
                        report["results"][name] = verdict
                        print(f"board: {name}: {verdict}", flush=True)
                    elif word == "METRIC":
                        key, _, value = rest.partition("=")
                        try:
                            value = float(value)
                        except ValueError:
                            pass
                        report["metrics"].setdefault(key, []).append(value)
                    elif word == "CAMERA":
                        if not args.camera_control:
                            raise BoardError("@@CAMERA without --camera-control")
                        if camera is None:
                            camera = CameraControl(args.camera_control)
                        print(f"board: camera {rest}: {camera.command(rest)}", flush=True)
                        report["camera_commands"] = report.get("camera_commands", 0) + 1
                    elif word == "EVENT":
                        report["events_s"].setdefault(rest, round(time.monotonic() - start, 2))
                    elif word == "TRIGGER-WAIT":
                        if qmp is None:
                            raise BoardError("@@TRIGGER-WAIT before @@BOOTED")
                        # QEMU holds the line high for ~100 ms per system_powerdown; a request
                        # inside that pulse re-arms it and makes no new edge, so space them.
                        time.sleep(max(0.0, last_trigger + MIN_TRIGGER_GAP_S - time.monotonic()))
                        qmp.execute("system_powerdown")
                        last_trigger = time.monotonic()
                        report["triggers"] += 1
                    elif word == "TRIGGER-STORM":
                        if qmp is None:
                            raise BoardError("@@TRIGGER-STORM before @@BOOTED")
                        hz, seconds = (float(v) for v in rest.split())
                        if qtest is None:
                            qtest = Qtest(qtest_path, find_device(qmp, "pl061"))
                        edges, took = qtest.storm(TRIGGER_LINE, hz, seconds)
                        print(f"board: storm of {edges} edges in {took:.2f} s", flush=True)
                        report["storm_edges"] = report.get("storm_edges", 0) + edges
                        report["storm_s"] = round(report.get("storm_s", 0) + took, 2)
                        last_trigger = time.monotonic()
                    elif word == "FILE":
                        name, _, text = rest.partition(" ")
                        files.setdefault(name, []).append(text + "\n")
                    elif word == "FILE-END":
                        name, _, size = rest.partition(" ")
                        data = "".join(files.get(name, [])).encode()
                        if len(data) != int(size):
                            raise BoardError(f"file {name}: {len(data)} bytes arrived, the "
                                             f"guest sent {size}")
                        path = os.path.join(args.work, name)
                        with open(path, "wb") as f:
                            f.write(data)
                        report["files"][name] = path
                    elif word == "DONE":
                        done_rc = int(rest)
        try:  # the guest powers off; PSCI SYSTEM_OFF ends qemu
            qemu.wait(timeout=15)
        except subprocess.TimeoutExpired:
            raise BoardError("the board did not power off within 15 s of @@DONE")
    except BoardError as e:
        error = str(e)
    finally:
        if qmp:
            qmp.close()
        if qtest:
            qtest.close()
        if camera:
            camera.close()
        if qemu.poll() is None:
            qemu.terminate()
            try:
                qemu.wait(timeout=5)
            except subprocess.TimeoutExpired:
                qemu.kill()
                qemu.wait()
        for path in (qmp_path, qtest_path):
            if os.path.exists(path):
                os.unlink(path)

    report["elapsed_s"] = round(time.monotonic() - start, 2)
    report["guest_rc"] = done_rc
    failures = []
    if error:
        failures.append(error)
    elif done_rc != 0:
        failures.append(f"the guest stage ended with {done_rc}")
    for name, verdict in report["results"].items():
        if not verdict.startswith("pass"):
            failures.append(f"step {name}: {verdict}")
    for name in filter(None, args.expect_steps.split(",")):
        if name not in report["results"]:
            failures.append(f"step {name} never reported a result")
    if not error and report["triggers"] != args.expect_triggers:
        failures.append(f"{report['triggers']} triggers sent, {args.expect_triggers} expected")
    report["failures"] = failures
    with open(os.path.join(args.work, "report.json"), "w", encoding="utf-8") as f:
        json.dump(report, f, indent=1)
    if failures:
        print("board: FAILED: " + "; ".join(failures), file=sys.stderr)
        print(f"board: last console lines ({console_path}):", file=sys.stderr)
        for line in tail:
            print("  | " + line, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
