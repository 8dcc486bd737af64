"""Generate and build only what is missing or stale; shared by verify, SIL and the demo."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sewt.codegen.build import Built, build_library, default_cc, is_current, read_build
from sewt.codegen.chain import Definitions, build_definitions
from sewt.codegen.config import Config
from sewt.codegen.generate import (
    Generated,
    definition_sha256,
    generate,
    generator_sha256,
    read_manifest,
)
from sewt.paths import DEFAULT_BUILD


@dataclass(frozen=True)
class Layout:
    """Where things go under a build root: generated C in gen/, the library in lib/."""

    root: Path = DEFAULT_BUILD

    @property
    def gen(self) -> Path:
        return self.root / "gen"

    @property
    def lib(self) -> Path:
        return self.root / "lib"


@dataclass(frozen=True)
class Pipeline:
    defs: Definitions
    generated: Generated
    built: Built
    regenerated: bool
    rebuilt: bool


def ensure_generated(
    defs: Definitions, gen_dir: Path, real: str = "double"
) -> tuple[Generated, bool]:
    manifest = read_manifest(gen_dir)
    if (
        manifest is not None
        and manifest.get("definition_sha256") == definition_sha256(defs)
        and manifest.get("generator_sha256") == generator_sha256()
        and manifest.get("real") == real
    ):
        return Generated(gen_dir, manifest), False
    return generate(defs, gen_dir, real), True


def ensure_built(
    cfg: Config, layout: Layout | None = None, cc: str | None = None
) -> Pipeline:
    layout = layout or Layout()
    cc = cc or default_cc()
    defs = build_definitions(cfg)
    generated, regenerated = ensure_generated(defs, layout.gen)
    built = read_build(layout.lib)
    rebuilt = False
    if built is None or not is_current(built, layout.gen, cc):
        built = build_library(layout.gen, layout.lib, cc)
        rebuilt = True
    return Pipeline(defs, generated, built, regenerated, rebuilt)
