"""`sewt verify --lockstep`: the built `sewt-target`, fed through UDP CAN, against the
independent end-to-end reference (codegen/target_reference.py), every stage, every step,
bit for bit.

Each run: XCP writes (raw packets, one per step, while DISARMED) calibrate the model's own
flap limits above the C limiter's (and, in the random run, every parameter across its
range); then the target is armed and steps through the run's rows. Every step sends each
DAQ message 0..3 times (uneven counts, distinct values, never two empty steps in a row, so
the DAQ stays fresh) in one or two cannelloni datagrams, and the stick/switches over the
command port as exact hex floats. The target's tick reply (model inputs and outputs, flap
angles after the limits, state) and its PWM datagram (decoded as the virtual wind tunnel
decodes it) are compared with the reference. The C limits are also read back from the
executable's symbols. A run whose flaps never move, or a proof in which the C limiter
never engages, fails: it would prove little.
"""

from __future__ import annotations

import math
import socket
import struct
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import can
import numpy as np

from sewt.codegen.chain import Definitions
from sewt.codegen.config import DEG
from sewt.codegen.interfaces import build_interfaces
from sewt.codegen.interfaces.can_daq import timeout_steps
from sewt.codegen.profiles import perturbed_params, scenario_profile
from sewt.codegen.target_reference import (
    OPERATOR_INPUTS,
    PWM_MAGIC,
    StepInputs,
    StepValues,
    TargetReference,
    decode_pwm_datagram,
    params_sha256,
    physical_limits,
    pwm_pulses,
)
from sewt.codegen.verify import hex_bits
from sewt.errors import UserError
from sewt.host.can_udp import encode_datagram
from sewt.host.target_lockstep import EXECUTABLE, StepResult, TargetProcess, free_udp_port

MAX_FRAMES = 3  # per message per step
CALIBRATED_RATE_FACTOR = 4.0  # the model's slew limit, times the C limiter's


@dataclass
class Run:
    name: str
    inputs: np.ndarray  # (n, model inputs): operator values and raw DAQ counts per step
    params: dict[str, float]  # written over XCP before arming


@dataclass(frozen=True)
class Mismatch:
    run: str
    stage: str
    step: int
    signal: str
    target: str
    reference: str
    count: int  # differing signals in that step

    def describe(self) -> str:
        return (f"sewt-target, {self.run}, stage {self.stage}, step {self.step}, signal "
                f"{self.signal}: target {self.target} vs reference {self.reference}")


@dataclass
class Report:
    steps: int = 0
    signals: int = 0
    mismatch: Mismatch | None = None
    problem: str = ""  # not a bit difference: the proof itself would be empty
    moved_steps: dict[str, int] = field(default_factory=dict)
    limited_steps: dict[str, int] = field(default_factory=dict)

    def line(self) -> str:
        head = f"1 blocks, {self.steps} steps, {self.signals} signals"
        if self.mismatch is not None:
            m = self.mismatch
            return f"NOT bit-exact: {head}, {m.count} mismatches; first in {m.describe()}"
        if self.problem:
            return f"NOT bit-exact: {head}, 0 mismatches, but {self.problem}"
        return f"bit-exact: {head}, 0 mismatches"

    def summary(self) -> str:
        return ", ".join(f"{run}: flaps moved in {self.moved_steps[run]} steps, C limits "
                         f"engaged in {self.limited_steps[run]}" for run in self.moved_steps)


# ---- the runs ---------------------------------------------------------------------------

def calibrated_limits(defs: Definitions) -> dict[str, float]:
    """The model's own flap limits set above the C limiter's: its angle limit at the top of
    its XCP range (30°), its slew several times faster, so only the C limiter holds them;
    and its engagement fades at their shortest."""
    params = {p.name: p for p in defs.model.params}
    c = physical_limits(defs)
    rate = min(CALIBRATED_RATE_FACTOR * c["sewt_target_flap_rate_limit_rad_s"],
               params["flap_rate_limit_rad_s"].hi)
    # the engagement fades at their shortest: a short run reaches full authority (and so the
    # C limits) soon after each switch-on
    fades = {n: p.lo for n, p in params.items() if n.endswith("fade_s")}
    return {"flap_limit_rad": params["flap_limit_rad"].hi, "flap_rate_limit_rad_s": rate,
            **fades}


def scenario_window(inputs: np.ndarray, names: list[str], steps: int | None) -> np.ndarray:
    """At most `steps` rows, centred on the first change of stick or controller switch, so a
    short run still covers the moment the controller starts to move the flaps."""
    if steps is None or steps >= inputs.shape[0]:
        return inputs
    cols = [names.index(OPERATOR_INPUTS["stick"]), names.index(OPERATOR_INPUTS["ctrl"])]
    changed = np.flatnonzero((np.diff(inputs[:, cols], axis=0) != 0).any(axis=1))
    event = int(changed[0]) + 1 if changed.size else 0
    start = min(max(event - steps // 2, 0), inputs.shape[0] - steps)
    return inputs[start:start + steps]


def random_run(defs: Definitions, n: int, rng: np.random.Generator) -> np.ndarray:
    """Stick anywhere within the supervisor's bound (beyond the pilot model's limit too),
    switches toggling, raw counts wandering over the whole range with jumps."""
    names = [s.name for s in defs.model.inputs]
    stick_max = 2.0 * defs.config.pilot.stick_rate_limit_deg_s * DEG
    out = np.zeros((n, len(names)))

    def dwell(values: Callable[[], float], longest: int) -> np.ndarray:
        col, k = np.empty(n), 0
        while k < n:
            d = int(rng.integers(1, longest))
            col[k:k + d] = values()
            k += d
        return col

    out[:, names.index(OPERATOR_INPUTS["stick"])] = dwell(
        lambda: float(rng.uniform(-0.999, 0.999)) * stick_max, 400)
    ctrl, k, on = np.empty(n), 0, True  # on first, then off and on again
    while k < n:
        d = int(rng.integers(200, 1500) if on else rng.integers(1, 300))
        ctrl[k:k + d], k, on = float(on), k + d, not on
    out[:, names.index(OPERATOR_INPUTS["ctrl"])] = ctrl
    out[:, names.index(OPERATOR_INPUTS["gla"])] = dwell(lambda: float(rng.random() < 0.7), 1500)
    for s in build_interfaces(defs.config).can.signals():
        span = s.raw_max - s.raw_min
        jumps = dwell(lambda: float(rng.choice([0.0, 0.0, 0.05, -0.1])), 800)
        walk = np.cumsum(rng.normal(0, span * 0.002, n)) + jumps * span
        mid = 0.5 * (s.raw_max + s.raw_min)
        out[:, names.index(s.model_input)] = np.clip(np.round(mid + walk), s.raw_min, s.raw_max)
    return out


def lockstep_runs(defs: Definitions, steps: int | None, seed: int) -> list[Run]:
    """The three scenarios (windows of `steps` around their first event, else whole) and a
    random run (`steps` or 5000 steps) with every parameter perturbed."""
    rng = np.random.default_rng(seed)
    names = [s.name for s in defs.model.inputs]
    limits = calibrated_limits(defs)
    runs = [Run(f"scenario {s}", scenario_window(scenario_profile(defs, s).inputs, names, steps),
                dict(limits)) for s in (1, 2, 3)]
    model = defs.model
    perturbed = dict(zip([p.name for p in model.params], perturbed_params(model, rng),
                         strict=True))
    runs.append(Run("random", random_run(defs, steps or 5000, rng), {**perturbed, **limits}))
    return runs


# Steps between the run's heartbeats: far inside the link timeout the run gives the target.
HEARTBEAT_STEPS = 500

# ---- XCP in lockstep: one request per step ----------------------------------------------

class LockstepXcp:
    """Just enough of an XCP-on-UDP master for a lockstep target, which answers only
    inside a step: CONNECT, seed & key, authenticated writes and heartbeats."""

    def __init__(self, port: int, secret: bytes) -> None:
        self.addr, self.secret, self.ctr = ("127.0.0.1", port), secret, 0
        self.session_key = b""  # after UNLOCK: authenticated commands (docs/xcp.md)
        self.auth_ctr = 0
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(5.0)

    def authenticated(self, sub: int, body: bytes) -> bytes:
        from sewt.host.xcp_client import auth_packet

        self.auth_ctr += 1
        return auth_packet(self.session_key, sub, body, self.auth_ctr)

    def heartbeat(self) -> bytes:
        """The supervising host's authenticated heartbeat: arming needs a fresh one."""
        from sewt.host.xcp_client import USER_HEARTBEAT

        return self.authenticated(USER_HEARTBEAT, b"\x00\x00")

    def send(self, packet: bytes) -> None:
        self.sock.sendto(struct.pack("<HH", len(packet), self.ctr) + packet, self.addr)
        self.ctr = (self.ctr + 1) & 0xFFFF

    def response(self, what: str) -> bytes:
        data = self.sock.recv(512)
        if len(data) < 5 or data[4] != 0xFF:
            raise UserError(f"sewt-target: XCP {what} refused: {data[4:].hex()}")
        return data[4:]

    def close(self) -> None:
        self.sock.close()


def xcp_requests(xcp: LockstepXcp, a2l_path: Path,
                 writes: dict[str, float]) -> Iterator[tuple[bytes, str, Callable[[bytes], None]]]:
    """(packet, what, on_response) one per step; a write is effective in its DOWNLOAD's step.
    Writes are authenticated (docs/xcp.md): the session key comes from the CAL/PAG seed."""
    from sewt.host.xcp_client import USER_AUTH_DOWNLOAD, A2l, key_from_seed, session_key

    a2l = A2l.load(a2l_path)
    seed: list[bytes] = []
    yield b"\xff\x00", "CONNECT", lambda _r: None
    yield b"\xf8\x00\x01", "GET_SEED", lambda r: seed.append(r[2:2 + r[1]])
    key = key_from_seed(xcp.secret, seed[0]) if seed else b""
    yield bytes([0xF7, len(key)]) + key, "UNLOCK", lambda _r: None
    xcp.session_key = session_key(xcp.secret, seed[0]) if seed else b""
    for name, value in writes.items():
        sig = a2l[name]
        data = sig.pack(value)
        body = bytes([len(data), 0]) + struct.pack("<I", sig.address) + data
        yield xcp.authenticated(USER_AUTH_DOWNLOAD, body), f"DOWNLOAD {name}", lambda _r: None
    # the session stays open: the run's heartbeats keep the target supervised (it arms
    # only then), as the supervising host's do
    yield xcp.heartbeat(), "HEARTBEAT", lambda _r: None


# ---- one run through the target and the reference ---------------------------------------

@dataclass
class _Host:
    """The host side of one run: what it sends, mirrored into the reference's StepInputs."""

    defs: Definitions
    rng: np.random.Generator
    empty_last: dict[str, bool] = field(default_factory=dict)
    seq: int = 0

    def __post_init__(self) -> None:
        from sewt.codegen.interfaces.dbc import to_cantools

        self.daq = build_interfaces(self.defs.config).can
        self.db = to_cantools(self.daq)
        self.names = [s.name for s in self.defs.model.inputs]
        lim = min(timeout_steps(m, self.defs.config.timing.ts_s) for m in self.daq.messages)
        self.allow_empty = lim >= 3  # an empty step must not make the DAQ stale

    def frames(self, row: np.ndarray, uneven: bool) -> list[can.Message]:
        out = []
        for m in self.daq.messages:
            n = int(self.rng.integers(0, MAX_FRAMES + 1)) if uneven else 1
            if n == 0 and (self.empty_last.get(m.name) or not self.allow_empty):
                n = 1
            self.empty_last[m.name] = n == 0
            msg = self.db.get_message_by_name(m.name)
            for _ in range(n):
                values = {}
                for s in m.signals:
                    v = int(row[self.names.index(s.model_input)])
                    jitter = int(self.rng.integers(-3, 4)) if uneven else 0
                    lo, hi = s.check_raw_range()  # the fault-free path: plausible counts
                    values[s.name] = min(max(v + jitter, lo), hi)
                data = msg.encode(values, scaling=False, strict=False, padding=False)
                out.append(can.Message(arbitration_id=m.frame_id, data=data,
                                       is_extended_id=m.extended))
        return out

    def datagrams(self, frames: list[can.Message]) -> list[bytes]:
        order = self.rng.permutation(len(frames))
        frames = [frames[i] for i in order]
        cut = int(self.rng.integers(0, len(frames) + 1)) if len(frames) > 1 else len(frames)
        parts = [p for p in (frames[:cut], frames[cut:]) if p]
        out = []
        for p in parts:
            out.append(encode_datagram(p, self.seq))
            self.seq += 1
        return out


def _bits(v: float) -> int:
    return int(np.array([v], dtype=np.float64).view(np.uint64)[0])


def _int_hex(v: int) -> str:
    return f"0x{v:08x} ({v})"


def compare_step(ref: TargetReference, want: StepValues, got: StepResult,
                 datagram: bytes, k: int) -> list[tuple[str, str, str, str]]:
    """Every differing (stage, signal, target, reference) of one step, in pipeline order."""
    out: list[tuple[str, str, str, str]] = []
    daq_inputs = set(ref.daq_inputs.values())
    # the DAQ, then the supervisor (it gates the controller switch), then the command port
    for daq in (True, False):
        if not daq and got.state != want.state:
            seen = f"{got.state} (faults 0x{got.faults:x})" if got.faults else got.state
            out.append(("supervisor", "state", seen, want.state))
        for i, name in enumerate(ref.input_names):
            if (name in daq_inputs) != daq:
                continue
            g = got.inputs[i] if i < len(got.inputs) else math.nan
            if _bits(g) != _bits(want.inputs[i]):
                out.append(("daq mean" if daq else "command port", name, hex_bits(g),
                            hex_bits(want.inputs[i])))
    for i, name in enumerate(ref.output_names):
        g = got.outputs[i] if i < len(got.outputs) else math.nan
        if _bits(g) != _bits(want.outputs[i]):
            out.append(("model", name, hex_bits(g), hex_bits(want.outputs[i])))
    for i in range(4):
        if _bits(got.flap_rad[i]) != _bits(want.flap_rad[i]):
            out.append(("flap limits", f"flap{i + 1}_rad", hex_bits(got.flap_rad[i]),
                        hex_bits(want.flap_rad[i])))
    magic, step, period, duty = decode_pwm_datagram(datagram)
    head = [("magic", magic, PWM_MAGIC), ("step", step, k + 1),
            ("period_ns", period, want.period_ns)]
    for name, g_int, w_int in head:
        if g_int != w_int:
            out.append(("pwm datagram", name, _int_hex(g_int), _int_hex(w_int)))
    for i in range(4):
        if duty[i] != want.pulse_ns[i]:
            out.append(("pwm datagram", f"flap{i + 1}_pulse_ns", _int_hex(duty[i]),
                        _int_hex(want.pulse_ns[i])))
    return out


def signals_per_step(ref: TargetReference) -> int:
    return len(ref.input_names) + 1 + len(ref.output_names) + 4 + 3 + 4


@dataclass(frozen=True)
class TraceRow:
    reference: StepValues
    target: StepResult  # the tick reply
    pulse_ns: list[int]  # the PWM datagram, as the servo gets it


@dataclass
class RunResult:
    steps: int
    mismatch: Mismatch | None
    moved: int
    limited: int


def run_one(exe: Path, defs: Definitions, run: Run, seed: int,
            wrapper: list[str] | None = None,
            trace: list[TraceRow] | None = None) -> RunResult:
    """One run; `trace` collects every step after arming."""
    ref = TargetReference(defs)
    host = _Host(defs, np.random.default_rng(seed))
    secret = bytes(np.random.default_rng(seed).integers(0, 256, 32, dtype=np.uint8))
    p_after = ref.params_with(run.params)
    pwm = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    pwm.bind(("127.0.0.1", 0))
    pwm.settimeout(5.0)
    xcp_port = free_udp_port()
    neutral = pwm_pulses(defs, [0.0] * 4)
    moved = limited = 0
    with tempfile.TemporaryDirectory(prefix="sewt-proof-") as tmp:
        key = Path(tmp) / "xcp.key"
        key.write_text(secret.hex())
        args = ["--xcp", f"127.0.0.1:{xcp_port}", "--key", str(key), "--allow-cmd-port-control",
                "--link-timeout-ms", "60000",
                "--params-sha256", params_sha256(ref.param_names, p_after)]
        xcp = LockstepXcp(xcp_port, secret)
        target = TargetProcess(exe, f"udp:127.0.0.1:{pwm.getsockname()[1]}", lockstep=True,
                               extra_args=args, wrapper=list(wrapper or []))
        try:
            target.start()
            bad_open = _neutral_datagram(pwm, neutral, "output opened")
            if bad_open:
                return RunResult(0, _mismatch(run, 0, bad_open), moved, limited)
            requests = xcp_requests(xcp, exe.parent / "sewt-target.a2l", run.params)
            first = run.inputs[0]
            k = 0
            # DISARMED: calibrate over XCP, one request per step, DAQ flowing
            for packet, what, on_response in requests:
                write = what.startswith("DOWNLOAD ")
                inp = StepInputs(params={what.split()[1]: run.params[what.split()[1]]}
                                 if write else {})
                xcp.send(packet)
                bad, _, _ = _step(target, host, ref, inp, first, False, pwm, k)
                on_response(xcp.response(what))
                if bad:
                    return RunResult(k + 1, _mismatch(run, k, bad), moved, limited)
                k += 1
            sent: dict[str, float] = {}
            for j, row in enumerate(run.inputs):
                inp = StepInputs(arm=j == 0)
                for word, name in OPERATOR_INPUTS.items():
                    v = float(row[ref.input_names.index(name)])
                    if word not in sent or sent[word].hex() != v.hex():
                        target.command(f"{word} {v.hex()}")  # held by the target
                        inp.operator[word] = sent[word] = v
                if inp.arm:
                    target.command("arm")
                beat = j % HEARTBEAT_STEPS == HEARTBEAT_STEPS - 1
                if beat:
                    xcp.send(xcp.heartbeat())
                bad, want, duty = _step(target, host, ref, inp, row, True, pwm, k, trace)
                if beat:
                    xcp.response("HEARTBEAT")
                if bad:
                    return RunResult(k + 1, _mismatch(run, k, bad), moved, limited)
                moved += duty != neutral
                limited += want.limited
                k += 1
            target.stop()  # quit: the servos are left holding neutral
            bad_exit = _neutral_datagram(pwm, neutral, "target quit")
            return RunResult(k, _mismatch(run, k, bad_exit) if bad_exit else None, moved, limited)
        finally:
            target.stop()
            xcp.close()
            pwm.close()


def _step(target: TargetProcess, host: _Host, ref: TargetReference, inp: StepInputs,
          row: np.ndarray, uneven: bool, pwm: socket.socket, k: int,
          trace: list[TraceRow] | None = None,
          ) -> tuple[list[tuple[str, str, str, str]], StepValues, list[int]]:
    """One step on both sides: the differences, the reference's values, the datagram's
    duty cycles."""
    inp.datagrams = host.datagrams(host.frames(row, uneven))
    for d in inp.datagrams:
        target.send_raw(d, frames=struct.unpack_from(">H", d, 3)[0])
    want = ref.step(inp)
    try:
        got = target.tick()
    except TimeoutError:
        return [("tick", "reply", "none within 5 s", "one per tick")], want, []
    try:
        datagram = pwm.recv(64)
        duty = decode_pwm_datagram(datagram)[3]
    except (TimeoutError, ValueError) as exc:
        return [("pwm datagram", "datagram", str(exc) or "none within 5 s", "one 28-byte "
                 "datagram per step")], want, []
    if trace is not None:
        trace.append(TraceRow(want, got, duty))
    return compare_step(ref, want, got, datagram, k), want, duty


def _neutral_datagram(pwm: socket.socket, neutral: list[int],
                      when: str) -> list[tuple[str, str, str, str]]:
    try:
        duty = decode_pwm_datagram(pwm.recv(64))[3]
    except (TimeoutError, ValueError) as exc:
        return [("pwm datagram", f"datagram ({when})", str(exc) or "none within 5 s",
                 "neutral pulses")]
    return [("pwm datagram", f"flap{i + 1}_pulse_ns ({when})", _int_hex(duty[i]),
             _int_hex(neutral[i]) + " neutral") for i in range(4) if duty[i] != neutral[i]]


def _mismatch(run: Run, k: int, bad: list[tuple[str, str, str, str]]) -> Mismatch:
    stage, signal, got, want = bad[0]
    return Mismatch(run.name, stage, k, signal, got, want, len(bad))


# ---- the C limits in the executable -----------------------------------------------------

def limits_in_executable(exe: Path) -> dict[str, float]:
    """The C limiter's constants, read from the ELF (symbol → section bytes)."""
    from elftools.elf.elffile import ELFFile

    wanted = {"sewt_target_flap_limit_rad", "sewt_target_flap_rate_limit_rad_s"}
    out: dict[str, float] = {}
    with exe.open("rb") as fh:
        elf = ELFFile(fh)
        symtab = elf.get_section_by_name(".symtab")
        if symtab is None:
            raise UserError(f"{exe}: no symbol table (stripped?): cannot read the C limits")
        fmt = "<d" if elf.little_endian else ">d"
        for sym in symtab.iter_symbols():
            if sym.name in wanted and isinstance(sym["st_shndx"], int):
                sec = elf.get_section(sym["st_shndx"])
                at = sym["st_value"] - sec["sh_addr"]
                out[sym.name] = struct.unpack(fmt, sec.data()[at:at + 8])[0]
    missing = wanted - out.keys()
    if missing:
        raise UserError(f"{exe}: symbols {', '.join(sorted(missing))} missing: not a sewt-target "
                        "of this version")
    return out


def check_limits_in_executable(exe: Path, defs: Definitions) -> Mismatch | None:
    got = limits_in_executable(exe)
    for name, want in physical_limits(defs).items():
        if _bits(got[name]) != _bits(want):
            return Mismatch("the executable", "C limits (ELF)", 0, name, hex_bits(got[name]),
                            hex_bits(want) + " from the configuration", 1)
    return None


def check_target(build_dir: Path, defs: Definitions, runs: list[Run], seed: int = 1,
                 progress: Callable[[str], None] = lambda _m: None,
                 wrapper: list[str] | None = None) -> Report:
    exe = Path(build_dir) / EXECUTABLE
    if not exe.is_file():
        raise UserError(f"{exe}: not built (run 'sewt build')")
    report = Report(signals=signals_per_step(TargetReference(defs)))
    report.mismatch = check_limits_in_executable(exe, defs)
    if report.mismatch is not None:
        return report
    for i, run in enumerate(runs):
        progress(f"lockstep: {run.name}, {run.inputs.shape[0]} steps through sewt-target")
        res = run_one(exe, defs, run, seed + i, wrapper)
        report.steps += res.steps
        report.moved_steps[run.name] = res.moved
        report.limited_steps[run.name] = res.limited
        if res.mismatch is not None:
            report.mismatch = res.mismatch
            return report
        if res.moved == 0:
            report.problem = f"the flaps never moved in {run.name}"
            return report
    if runs and sum(report.limited_steps.values()) == 0:
        report.problem = "the C flap limits never engaged"
    return report
