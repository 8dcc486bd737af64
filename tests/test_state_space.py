"""The loop path for big controllers (codegen/state_space.py): chosen above the threshold,
generated as loops over constant arrays, and bit-exact with CasADi's own evaluation."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from sewt.codegen import state_space
from sewt.codegen.blocks import inner_loop
from sewt.codegen.config import Config
from sewt.codegen.design_file import Design
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.codegen.profiles import random_block_profile, random_model_profile
from sewt.codegen.verify import check_profile

ORDER = 150  # big enough for the loop path, small enough to check in seconds


def random_design(order: int, seed: int = 0) -> Design:
    """A dense, stable discrete controller (the shape of bench/scale.py's)."""
    rng = np.random.default_rng(seed + order)
    q, _ = np.linalg.qr(rng.normal(size=(order, order)))
    a = q @ np.diag(rng.uniform(0.9, 0.999, order)) @ q.T
    return Design(name=f"test-order-{order}", a=a, b=rng.normal(0, 1e-3, (order, 6)),
                  c=rng.normal(0, 1e-3, (4, order)), d=rng.normal(0, 1e-3, (4, 6)),
                  ts_s=0.001, description="test only")


def _inner_loop_c(order: int) -> str:
    blk = inner_loop.build(Config(), random_design(order))
    cg = ca.CodeGenerator("t.c", {"casadi_int": "int", "avoid_stack": True})
    cg.add(blk.function)
    return str(cg.dump())


@pytest.mark.parametrize("order", [1, 24, state_space.LOOP_ORDER_THRESHOLD])
def test_up_to_the_threshold_the_products_stay_scalar_sx(order: int) -> None:
    assert not state_space.use_loops(order)
    assert "casadi_mtimes" not in _inner_loop_c(order)


def test_above_the_threshold_the_products_are_loops_over_constant_arrays() -> None:
    order = state_space.LOOP_ORDER_THRESHOLD + 1
    assert state_space.use_loops(order)
    text = _inner_loop_c(order)
    assert "casadi_mtimes_dense" in text
    assert f"static const casadi_real casadi_c0[{order * order}]" in text
    # the C grows with the matrix data, not with one statement per multiply-add
    assert text.count("\n") < 20 * order * order // 8


def test_a_zero_entry_keeps_the_dense_loop() -> None:
    design = random_design(state_space.LOOP_ORDER_THRESHOLD + 1)
    design.a[3, :] = 0.0
    f = state_space.loop_function("t", design.a, design.b, design.c, design.d)
    cg = ca.CodeGenerator("t.c", {"casadi_int": "int"})
    cg.add(f)
    assert "casadi_mtimes_dense" in str(cg.dump())


@pytest.fixture(scope="module")
def big_lib(tmp_path_factory: pytest.TempPathFactory) -> ModelLibrary:
    root = tmp_path_factory.mktemp("order150")
    path = root / "design.json"
    random_design(ORDER).save(path)
    cfg = Config.model_validate({"inner_loop": {"design_file": str(path)}})
    return ModelLibrary.ensure(cfg, Layout(root))


def test_the_loop_path_is_what_was_generated(big_lib: ModelLibrary) -> None:
    gen = big_lib.path.parent.parent / "gen"
    for stem in ("sewt_inner_loop_casadi", "sewt_model_casadi"):
        assert "casadi_mtimes_dense" in (gen / f"{stem}.c").read_text()


@pytest.mark.parametrize("name", ["inner_loop", "model"])
def test_loop_path_is_bit_exact_with_casadi(big_lib: ModelLibrary, name: str) -> None:
    rng = np.random.default_rng(7)
    inst = big_lib.instance(name)
    block = inst.block
    if name == "model":
        profile = random_model_profile(big_lib.defs, 3000, rng)
    else:
        profile = random_block_profile(block, 3000, rng)
    x0 = np.array(block.initial_state())
    x_rand = x0 + rng.normal(0, 0.5, x0.shape)  # dense, non-zero state: every product counts
    p0 = np.array(block.param_values())
    for start in (x0, x_rand):
        bad = check_profile(inst, profile, start, p0)
        assert bad is None, bad.describe()
    y, _ = inst.run_with_states(profile.inputs)
    assert np.count_nonzero(y[:, :4]) > 1000  # the flaps moved: the test compares something


def _left_to_right(m: np.ndarray, v: np.ndarray) -> list[float]:
    """Each row as +0.0, then one rounded product and one rounded add per column, in
    column order: the operation sequence docs/proof.md claims for both sides."""
    out = []
    for row in m:
        acc = 0.0
        for a, b in zip(row.tolist(), v.tolist(), strict=True):
            acc = acc + a * b
        out.append(acc)
    return out


def test_casadi_evaluates_the_loops_as_a_left_to_right_sum() -> None:
    design = random_design(state_space.LOOP_ORDER_THRESHOLD + 6, seed=5)
    f = state_space.loop_function("t", design.a, design.b, design.c, design.d)
    rng = np.random.default_rng(9)
    x, u = rng.normal(size=design.order), rng.normal(size=6)
    x_next, y = (np.asarray(v).ravel() for v in f(x, u))
    want_x = np.add(_left_to_right(design.a, x), _left_to_right(design.b, u))
    want_y = np.add(_left_to_right(design.c, x), _left_to_right(design.d, u))
    assert np.array_equal(x_next.view(np.uint64), want_x.view(np.uint64))
    assert np.array_equal(y.view(np.uint64), want_y.view(np.uint64))
