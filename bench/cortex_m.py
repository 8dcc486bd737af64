"""The generated model compiled for Cortex-M4F with arm-none-eabi-gcc: code and static data."""

from __future__ import annotations

import shutil
import subprocess
from typing import Any

from bench.common import BENCH_BUILD, ROOT, log
from sewt.codegen.build import CASADI_EXTRA, PINNED_CFLAGS
from sewt.codegen.chain import build_definitions
from sewt.codegen.config import Config
from sewt.codegen.pipeline import ensure_generated

CC, SIZE = "arm-none-eabi-gcc", "arm-none-eabi-size"
MCU_FLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]


def sizes(real: str) -> dict[str, int]:
    gen, _ = ensure_generated(build_definitions(Config()), BENCH_BUILD / f"mcu_{real}" / "gen",
                              real)
    out = BENCH_BUILD / f"mcu_{real}" / "obj"
    out.mkdir(parents=True, exist_ok=True)
    sources = [gen.out_dir / "sewt_model.c", gen.out_dir / "sewt_model_casadi.c",
               ROOT / "bench" / "c" / "mcu_instance.c"]
    objects = []
    for src in sources:
        obj = out / (src.stem + ".o")
        extra = CASADI_EXTRA if src.stem.endswith("_casadi") else []
        subprocess.run([CC, *PINNED_CFLAGS, *extra, *MCU_FLAGS, "-ffunction-sections",
                        f"-I{gen.out_dir}", "-c", str(src), "-o", str(obj)], check=True)
        objects.append(str(obj))
    text = subprocess.run([SIZE, "-t", *objects], check=True, capture_output=True,
                          text=True).stdout.splitlines()[-1].split()
    return {"text": int(text[0]), "data": int(text[1]), "bss": int(text[2])}


def run() -> dict[str, Any]:
    if shutil.which(CC) is None:
        log("cortex-m: arm-none-eabi-gcc not installed (apt-get install gcc-arm-none-eabi)")
        return {"cortex_m4": None}
    result = {}
    for real in ("double", "float"):
        s = sizes(real)
        log(f"cortex-m4 {real}: code {s['text']} B, static data {s['data'] + s['bss']} B")
        result[real] = {"code_bytes": s["text"], "static_data_bytes": s["data"] + s["bss"]}
    return {"cortex_m4": result}


def main() -> None:
    print(run())


if __name__ == "__main__":
    main()
