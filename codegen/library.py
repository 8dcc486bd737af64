"""The generated shared library, loaded through cffi: blocks as Python objects.

Used by `sewt verify` to run the C side, by the SIL to run the controller and roll
simulation exactly as the target does, and by the tests.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cffi
import numpy as np

from sewt.codegen.block import Block
from sewt.codegen.chain import Definitions
from sewt.codegen.config import Config
from sewt.codegen.pipeline import Layout, ensure_built


class BlockInstance:
    """One initialized instance of a generated block, owned by Python memory."""

    def __init__(self, lib: ModelLibrary, block: Block) -> None:
        self._lib, self._ffi, self.block = lib, lib.ffi, block
        self._c = lib.dll
        self._fn = {
            op: getattr(self._c, f"{block.c_name}_{op}")
            for op in ("initialize", "terminate", "get_state", "set_state",
                       "get_params", "set_params", "run")
        }
        size = getattr(self._c, f"{block.c_name}_sizeof")()
        self._mem = self._ffi.new("char[]", size)
        self.inputs = [s.name for s in block.inputs]
        self.outputs = [s.name for s in block.outputs]
        self.states = [s.name for s in block.states]
        self.params = [p.name for p in block.params]
        self.reset()

    def reset(self) -> None:
        if self._fn["initialize"](self._mem) != 0:
            raise RuntimeError(f"{self.block.c_name}: built for another real type than double")

    def _buf(self, array: np.ndarray) -> object:
        return self._ffi.cast("double *", self._ffi.from_buffer(array))

    def run(self, u: np.ndarray) -> np.ndarray:
        """Run len(u) steps in C; returns the outputs, one row per step."""
        y, _ = self.run_with_states(u)
        return y

    def run_with_states(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = np.ascontiguousarray(u, dtype=np.float64).reshape(-1, len(self.inputs))
        n = u.shape[0]
        y = np.zeros((n, len(self.outputs)))
        x = np.zeros((n, max(len(self.states), 1)))
        self._fn["run"](self._mem, n, self._buf(u), self._buf(y), self._buf(x))
        return y, x[:, : len(self.states)]

    def step(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        return self.run(np.asarray(u, dtype=np.float64).reshape(1, -1))[0]

    def get_state(self) -> np.ndarray:
        x = np.zeros(max(len(self.states), 1))
        self._fn["get_state"](self._mem, self._buf(x))
        return x[: len(self.states)]

    def set_state(self, x: Sequence[float] | np.ndarray) -> None:
        arr = np.ascontiguousarray(x, dtype=np.float64)
        if arr.shape != (len(self.states),):
            raise ValueError(f"{self.block.name}: state needs {len(self.states)} values")
        self._fn["set_state"](self._mem, self._buf(arr if arr.size else np.zeros(1)))

    def get_params(self) -> np.ndarray:
        p = np.zeros(max(len(self.params), 1))
        self._fn["get_params"](self._mem, self._buf(p))
        return p[: len(self.params)]

    def set_params(self, p: Sequence[float] | np.ndarray) -> None:
        arr = np.ascontiguousarray(p, dtype=np.float64)
        if arr.shape != (len(self.params),):
            raise ValueError(f"{self.block.name}: parameters need {len(self.params)} values")
        self._fn["set_params"](self._mem, self._buf(arr if arr.size else np.zeros(1)))

    def set_param(self, name: str, value: float) -> None:
        p = self.get_params()
        p[self.params.index(name)] = value
        self.set_params(p)


class ModelLibrary:
    def __init__(self, library: Path, ffi_header: Path, defs: Definitions) -> None:
        self.ffi = cffi.FFI()
        self.ffi.cdef(ffi_header.read_text())
        self.dll = self.ffi.dlopen(str(library.resolve()))
        self.defs = defs
        self.path = library

    @classmethod
    def ensure(
        cls, cfg: Config | None = None, layout: Layout | None = None, cc: str | None = None
    ) -> ModelLibrary:
        """Generate and build into build/ if missing or stale, then load."""
        pipe = ensure_built(cfg or Config(), layout, cc)
        return cls(pipe.built.library, pipe.generated.out_dir / "sewt_ffi.h", pipe.defs)

    def block(self, name: str) -> Block:
        if name == "model":
            return self.defs.model
        if name not in self.defs.blocks:
            raise KeyError(f"no block {name!r}; have model, {', '.join(self.defs.blocks)}")
        return self.defs.blocks[name]

    def instance(self, name: str = "model") -> BlockInstance:
        return BlockInstance(self, self.block(name))
