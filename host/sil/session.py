"""One SIL run from a configuration: scenario, wing, library, metrics, outputs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sewt.codegen.config import Config
from sewt.errors import UserError
from sewt.host.sil import metrics, plots, runner, scenarios, trace
from sewt.host.wing.model import WingModel, load_wing


@dataclass
class SilResult:
    scenario: scenarios.Scenario
    trace: runner.Trace
    metrics: dict[str, Any]
    accepted: bool


def run(cfg: Config, number: int, wing: WingModel | None = None,
        instances: runner.Instances | None = None,
        build_root: Path | None = None, gust_amplitude_m_s: float | None = None,
        gust_frequency_hz: float = 8.5, record: bool = False) -> SilResult:
    """`record`: keep what `sewt replay` needs (the model's inputs and states per step)."""
    wing = wing or load_wing()
    sc = scenarios.get(number, gust_amplitude_m_s or wing.gust_amplitude_m_s, gust_frequency_hz)
    tr = runner.run(cfg, wing, sc, instances or runner.library_instances(cfg, build_root),
                    record=record)
    m = metrics.compute(tr, sc, cfg)
    return SilResult(sc, tr, m, metrics.accepted(number, m, cfg))


def write_outputs(res: SilResult, cfg: Config, plots_dir: Path | None,
                  trace_file: Path | None, record_file: Path | None = None,
                  meta: dict[str, str] | None = None) -> list[Path]:
    """Each output whole or not at all; one that cannot be written (after the run) does not
    keep the others from being written, and its data is kept elsewhere: the UserError at
    the end says where (sewt.atomic.write_kept, recording.write_mf4)."""
    written: list[Path] = []
    failed: list[str] = []

    def attempt(write: Callable[[], list[Path]]) -> None:
        try:
            written.extend(write())
        except UserError as exc:
            failed.append(str(exc))

    if record_file is not None:
        from sewt.host.recording import write_mf4

        attempt(lambda: [write_mf4(trace.recording(res.trace, cfg, res.scenario.number,
                                                   meta or {}), record_file)])
    if plots_dir is not None:
        attempt(lambda: plots.write(res.trace, res.scenario, cfg, plots_dir))
    if trace_file is not None:
        def csv_trace() -> list[Path]:
            trace.write(res.trace, trace_file)
            return [trace_file]

        attempt(csv_trace)
    if failed:
        raise UserError("; ".join(failed))
    return written


def table(res: SilResult) -> str:
    lines = [f"scenario {res.scenario.number}: {res.scenario.title}"]
    for k, v in res.metrics.items():
        shown = f"{v:10.4f}" if isinstance(v, float) else str(v)
        lines.append(f"  {k:28s} {shown}")
    verdict = "PASS" if res.accepted else "FAIL"
    lines.append(f"  acceptance ({metrics.ACCEPTANCE[res.scenario.number]}): {verdict}")
    return "\n".join(lines)
