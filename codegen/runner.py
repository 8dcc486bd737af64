"""Blocks run by the stand-alone verification executable, possibly under an emulator.

Same interface as `library.BlockInstance`, so `verify()` proves a cross-compiled build
(e.g. aarch64 under qemu-aarch64) exactly as it proves the host's shared library.
"""

from __future__ import annotations

import shlex
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sewt.codegen.block import Block
from sewt.codegen.chain import Definitions
from sewt.codegen.toolchain import run_tool

# One request (a block's whole profile) under an emulator takes seconds; a hung one must end.
RUNNER_TIMEOUT_S = 600.0


class RunnerInstance:
    def __init__(self, lib: RunnerLibrary, block: Block, index: int) -> None:
        self._lib, self.block, self._index = lib, block, index
        self.inputs = [s.name for s in block.inputs]
        self.outputs = [s.name for s in block.outputs]
        self.states = [s.name for s in block.states]
        self.params = [p.name for p in block.params]
        self.reset()

    def _call(self, mode: int, n: int, x0: np.ndarray, p: np.ndarray, u: np.ndarray) -> bytes:
        with tempfile.TemporaryDirectory() as tmp:
            req, resp = Path(tmp) / "req", Path(tmp) / "resp"
            head = np.array([self._index, mode], dtype="<i4").tobytes()
            body = [np.array([n], dtype="<i8"), *(a.astype("<f8") for a in (x0, p, u))]
            req.write_bytes(head + b"".join(a.tobytes() for a in body))
            cmd = [*self._lib.runner, str(self._lib.exe), str(req), str(resp)]
            # a hung emulator ends in one error line, its process group killed
            run_tool(cmd, shlex.join(cmd), RUNNER_TIMEOUT_S)
            return resp.read_bytes()

    def reset(self) -> None:
        data = np.frombuffer(self._call(1, 0, np.zeros(len(self.states)),
                                        np.zeros(len(self.params)), np.zeros(0)), dtype="<f8")
        self._p = data[: len(self.params)].copy()
        self._x = data[len(self.params):].copy()

    def defaults_after_use(
        self, x0: np.ndarray, p: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Run `u` from (x0, p) in one instance, set x0 again, initialize it, return its parameters
        and state: what `initialize()` leaves in a used instance."""
        u = np.ascontiguousarray(u, dtype=np.float64).reshape(-1, len(self.inputs))
        data = np.frombuffer(self._call(2, u.shape[0], np.asarray(x0, dtype=float),
                                        np.asarray(p, dtype=float), u.ravel()), dtype="<f8")
        return data[: len(self.params)].copy(), data[len(self.params):].copy()

    def run_with_states(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = np.ascontiguousarray(u, dtype=np.float64).reshape(-1, len(self.inputs))
        n = u.shape[0]
        data = np.frombuffer(self._call(0, n, self._x, self._p, u.ravel()), dtype="<f8")
        ny = n * len(self.outputs)
        y = data[:ny].reshape(n, len(self.outputs))
        x = data[ny:].reshape(n, len(self.states))
        if len(self.states) and n:
            self._x = x[-1].copy()
        return y, x

    def run(self, u: np.ndarray) -> np.ndarray:
        return self.run_with_states(u)[0]

    def get_state(self) -> np.ndarray:
        return self._x.copy()

    def set_state(self, x: Sequence[float] | np.ndarray) -> None:
        self._x = np.asarray(x, dtype=np.float64).copy()

    def get_params(self) -> np.ndarray:
        return self._p.copy()

    def set_params(self, p: Sequence[float] | np.ndarray) -> None:
        self._p = np.asarray(p, dtype=np.float64).copy()


class RunnerLibrary:
    """The verification executable and the command prefix that runs it (e.g. qemu-aarch64)."""

    def __init__(self, exe: Path, defs: Definitions, runner: Sequence[str] = ()) -> None:
        self.exe, self.defs, self.runner = exe, defs, list(runner)
        self._order = [b.name for b in defs.all_blocks()]

    def instance(self, name: str = "model") -> RunnerInstance:
        block = self.defs.model if name == "model" else self.defs.blocks[name]
        return RunnerInstance(self, block, self._order.index(name))
