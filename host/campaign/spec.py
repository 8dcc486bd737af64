"""A campaign spec (TOML): which scenario, what to vary, what to record, what is accepted.

The spec is validated completely before anything runs: every parameter key must name a
number in the configuration, the wing parameter file or the scenario's arguments, and
every case it expands to must be a valid configuration and wing. A fault is one line
naming file, line, key and what is allowed (UserError, exit 2).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from sewt import __version__
from sewt.codegen.config import BlockBoundError, Config, check_blocks, load_config
from sewt.errors import UserError
from sewt.host.campaign.scenario import FACTORIES, known, scenario_args
from sewt.host.wing.params import DEFAULT_FILE, WingParams, load_params

FORMAT = "sewt-campaign/1"  # bump when what a case hash covers changes
TABLES = {"campaign", "fixed", "vary", "record", "accept", "report"}
CAMPAIGN_KEYS = {"scenario", "config", "wing", "samples", "seed", "title"}
VARY_KEYS = {"key", "values", "range", "distribution", "bounds", "mean", "std"}
DISTRIBUTIONS = ("uniform", "normal")
PREFIXES = "config.<section>.<key>, wing.<section>.<key> or scenario.<argument>"


@dataclass(frozen=True)
class Vary:
    key: str
    line: int
    values: tuple[float, ...] = ()        # a grid axis
    distribution: str = ""                # or a Monte Carlo draw
    bounds: tuple[float, float] | None = None
    mean: float = 0.0
    std: float = 0.0

    def draw(self, rng: np.random.Generator) -> float:
        if self.distribution == "uniform":
            assert self.bounds is not None
            return float(rng.uniform(*self.bounds))
        for _ in range(10_000):  # normal, truncated to its bounds by rejection
            x = float(rng.normal(self.mean, self.std))
            if self.bounds is None or self.bounds[0] <= x <= self.bounds[1]:
                return x
        raise UserError(f"{self.key}: bounds {self.bounds} hold almost none of the normal "
                        f"distribution (mean {self.mean}, std {self.std})")


@dataclass
class Spec:
    path: Path
    scenario: int
    title: str
    base_config: dict[str, Any]
    base_wing: dict[str, Any]
    fixed: dict[str, float]
    vary: list[Vary]
    samples: int
    seed: int
    metrics: list[str]
    accept: dict[str, dict[str, float]] | None
    report_map: list[str]
    tasks: list[dict[str, Any]] = field(default_factory=list)

    @property
    def swept(self) -> list[str]:
        return [v.key for v in self.vary]


def load(path: str | Path) -> Spec:
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{p}: campaign spec not found")
    text = p.read_text(encoding="utf-8")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{p}: not valid TOML: {exc}") from None
    return _Parser(p, text, doc).spec()


class _Parser:
    def __init__(self, path: Path, text: str, doc: dict[str, Any]) -> None:
        self.path, self.doc = path, doc
        self.lines = text.splitlines()

    # -- errors with a line -------------------------------------------------------------
    def line_of(self, table: str, key: str | None = None, occurrence: int = 0) -> int | None:
        """Line of `key` inside the `occurrence`-th [table] / [[table]], or of the header."""
        header = re.compile(rf"\[\[?\s*{re.escape(table)}\s*\]\]?$")
        seen, inside, found = -1, False, None
        for n, raw in enumerate(self.lines, start=1):
            line = raw.split("#", 1)[0].strip()
            if line.startswith("["):
                inside = bool(header.match(line)) and (seen := seen + 1) == occurrence
                if inside and key is None:
                    return n
                found = n if inside else found
                continue
            if inside and key is not None and re.match(
                    rf"""("{re.escape(key)}"|'{re.escape(key)}'|{re.escape(key)})\s*=""", line):
                return n
        if found is None and table == "campaign" and key is not None:  # top-level keys
            for n, raw in enumerate(self.lines, start=1):
                if re.match(rf"{re.escape(key)}\s*=", raw.strip()):
                    return n
        return found

    def fail(self, line: int | None, msg: str) -> UserError:
        where = f"{self.path}:{line}" if line else str(self.path)
        return UserError(f"{where}: {msg}")

    # -- sections -----------------------------------------------------------------------
    def spec(self) -> Spec:
        for key in self.doc:
            if key not in TABLES:
                raise self.fail(self.line_of(key) or self.line_of("campaign", key),
                                f"unknown table or key '{key}'; allowed: "
                                f"{', '.join(f'[{t}]' for t in sorted(TABLES))}")
        camp = self.table("campaign")
        for key in camp:
            if key not in CAMPAIGN_KEYS:
                raise self.fail(self.line_of("campaign", key), f"campaign.{key}: unknown key; "
                                f"allowed: {', '.join(sorted(CAMPAIGN_KEYS))}")
        number = camp.get("scenario")
        if not isinstance(number, int) or isinstance(number, bool) or not known(number):
            raise self.fail(self.line_of("campaign", "scenario") or self.line_of("campaign"),
                            f"campaign.scenario = {number!r}: expected a scenario number of "
                            f"`sewt sil` ({', '.join(map(str, sorted(FACTORIES)))})")
        base_config = self.base_config(camp.get("config"))
        base_wing = self.base_wing(camp.get("wing"))
        vary = [self.vary(i, entry) for i, entry in enumerate(self.array("vary"))]
        fixed = self.fixed(number, base_config, base_wing)
        seen: set[str] = set(fixed)
        for v in vary:
            self.check_key(v.key, v.line, number, base_config, base_wing)
            if v.key in seen:
                raise self.fail(v.line, f"{v.key}: given twice (in [fixed] or [[vary]])")
            seen.add(v.key)
        draws = any(v.distribution for v in vary)
        samples = self.int_key(camp, "samples", 1 if not draws else None, 1, 1_000_000)
        if "samples" in camp and not draws:
            raise self.fail(self.line_of("campaign", "samples"), "campaign.samples: needs at "
                            "least one [[vary]] with a distribution (uniform or normal)")
        seed = self.int_key(camp, "seed", 0, 0, 2**63 - 1)
        record = self.table("record")
        for key in record:
            if key != "metrics":
                raise self.fail(self.line_of("record", key),
                                f"record.{key}: unknown key; allowed: metrics")
        metrics = record.get("metrics", [])
        if not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics):
            raise self.fail(self.line_of("record", "metrics"), "record.metrics: expected a list "
                            "of `sewt sil N --json` keys")
        spec = Spec(self.path, number, str(camp.get("title", self.path.stem)), base_config,
                    base_wing, fixed, vary, samples, seed, list(metrics), self.accept(),
                    self.report_map(vary))
        spec.tasks = self.expand(spec)
        return spec

    def table(self, name: str) -> dict[str, Any]:
        value = self.doc.get(name, {})
        if not isinstance(value, dict):
            raise self.fail(self.line_of(name), f"'{name}' must be a table [{name}]")
        return value

    def array(self, name: str) -> list[dict[str, Any]]:
        value = self.doc.get(name, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.fail(self.line_of(name) or self.line_of("campaign", name),
                            f"'{name}' must be an array of tables [[{name}]]")
        return value

    def int_key(self, table: dict[str, Any], key: str, default: int | None, lo: int,
                hi: int) -> int:
        value = table.get(key, default)
        if value is None:
            raise self.fail(self.line_of("campaign"), f"campaign.{key}: required with a "
                            "distribution (the number of Monte Carlo draws)")
        if not isinstance(value, int) or isinstance(value, bool) or not lo <= value <= hi:
            raise self.fail(self.line_of("campaign", key),
                            f"campaign.{key} = {value!r}: expected an integer {lo}..{hi}")
        return value

    def relative(self, value: Any, key: str) -> Path:
        if not isinstance(value, str):
            raise self.fail(self.line_of("campaign", key),
                            f"campaign.{key}: expected a file path (relative to the spec)")
        p = Path(value)
        return p if p.is_absolute() else self.path.parent / p

    def base_config(self, value: Any) -> dict[str, Any]:
        if value is None:
            return Config().model_dump(mode="json")
        return load_config(self.relative(value, "config")).model_dump(mode="json")

    def base_wing(self, value: Any) -> dict[str, Any]:
        p = DEFAULT_FILE if value is None else self.relative(value, "wing")
        if p.suffix.lower() != ".toml":
            raise self.fail(self.line_of("campaign", "wing"), f"campaign.wing = {value!r}: "
                            "expected a .toml wing parameter file (a campaign varies its "
                            "parameters; a .mat/.npz state space has none)")
        return load_params(p).model_dump(mode="json")

    # -- parameters ---------------------------------------------------------------------
    def fixed(self, number: int, cfg: dict[str, Any], wing: dict[str, Any]) -> dict[str, float]:
        out: dict[str, float] = {}
        for key, value in self.table("fixed").items():
            line = self.line_of("fixed", key)
            self.check_key(key, line, number, cfg, wing)
            out[key] = self.number(value, line, f"fixed {key}")
        return out

    def vary(self, i: int, entry: dict[str, Any]) -> Vary:
        head = self.line_of("vary", None, i)
        for k in entry:
            if k not in VARY_KEYS:
                raise self.fail(self.line_of("vary", k, i) or head, f"vary.{k}: unknown key; "
                                f"allowed: {', '.join(sorted(VARY_KEYS))}")
        key = entry.get("key")
        if not isinstance(key, str):
            raise self.fail(head, f"[[vary]] needs key = \"...\" ({PREFIXES})")
        line = self.line_of("vary", "key", i) or head
        kinds = [k for k in ("values", "range", "distribution") if k in entry]
        if len(kinds) != 1:
            raise self.fail(line, f"vary {key}: give exactly one of values = [...], "
                            "range = [lo, hi, n] or distribution = \"uniform\"|\"normal\"")
        kind = kinds[0]
        kline = self.line_of("vary", kind, i) or line
        if kind == "values":
            values = entry["values"]
            if not isinstance(values, list) or not values:
                raise self.fail(kline, f"vary {key}: values must be a non-empty list of numbers")
            return Vary(key, line, tuple(self.number(v, kline, f"vary {key}") for v in values))
        if kind == "range":
            r = entry["range"]
            if (not isinstance(r, list) or len(r) != 3 or not isinstance(r[2], int)
                    or isinstance(r[2], bool) or r[2] < 1):
                raise self.fail(kline, f"vary {key}: range must be [lo, hi, n] with n an "
                                "integer >= 1 (n points from lo to hi, both included)")
            lo, hi = (self.number(v, kline, f"vary {key}") for v in r[:2])
            return Vary(key, line, tuple(float(x) for x in np.linspace(lo, hi, r[2])))
        dist = entry["distribution"]
        if dist not in DISTRIBUTIONS:
            raise self.fail(kline, f"vary {key}: distribution = {dist!r}: expected "
                            f"{' or '.join(DISTRIBUTIONS)}")
        bounds = self.bounds(entry.get("bounds"), self.line_of("vary", "bounds", i) or line, key)
        if dist == "uniform":
            if bounds is None or "mean" in entry or "std" in entry:
                raise self.fail(kline, f"vary {key}: uniform takes bounds = [lo, hi] only")
            return Vary(key, line, distribution=dist, bounds=bounds)
        if "mean" not in entry or "std" not in entry:
            raise self.fail(kline, f"vary {key}: normal needs mean and std (bounds optional)")
        mean = self.number(entry["mean"], self.line_of("vary", "mean", i), f"vary {key} mean")
        std = self.number(entry["std"], self.line_of("vary", "std", i), f"vary {key} std")
        if std <= 0:
            raise self.fail(self.line_of("vary", "std", i), f"vary {key}: std must be > 0")
        return Vary(key, line, distribution=dist, bounds=bounds, mean=mean, std=std)

    def bounds(self, value: Any, line: int | None, key: str) -> tuple[float, float] | None:
        if value is None:
            return None
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(line, f"vary {key}: bounds must be [lo, hi]")
        lo, hi = (self.number(v, line, f"vary {key} bounds") for v in value)
        if not lo < hi:
            raise self.fail(line, f"vary {key}: bounds need lo < hi (got {lo}, {hi})")
        return lo, hi

    def number(self, value: Any, line: int | None, what: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(line, f"{what}: {value!r} is not a number")
        if not np.isfinite(value):
            raise self.fail(line, f"{what}: {value!r}: expected a finite number")
        return float(value)

    def check_key(self, key: str, line: int | None, number: int, cfg: dict[str, Any],
                  wing: dict[str, Any]) -> None:
        root, _, rest = key.partition(".")
        if root == "scenario":
            allowed = scenario_args(number)
            if rest not in allowed:
                raise self.fail(line, f"{key}: scenario {number} has no argument '{rest}'; "
                                f"allowed: {', '.join('scenario.' + a for a in allowed)}")
            return
        if root not in ("config", "wing") or not rest:
            raise self.fail(line, f"'{key}': unknown parameter; allowed: {PREFIXES}")
        doc = cfg if root == "config" else wing
        try:
            parent, index = _resolve(doc, rest.split("."))
        except LookupError as exc:
            raise self.fail(line, f"{key}: {exc.args[0]}") from None
        leaf = parent[index]
        if isinstance(leaf, bool) or not isinstance(leaf, int | float):
            raise self.fail(line, f"{key}: is {type(leaf).__name__} {leaf!r}, not a number")

    def accept(self) -> dict[str, dict[str, float]] | None:
        if "accept" not in self.doc:
            return None
        out: dict[str, dict[str, float]] = {}
        for metric, rule in self.table("accept").items():
            line = self.line_of("accept", metric)
            if not isinstance(rule, dict) or not rule or set(rule) - {"min", "max"}:
                raise self.fail(line, f"accept.{metric}: expected {{ min = X }}, {{ max = Y }} "
                                "or both (the metric of `sewt sil N --json` within them)")
            out[metric] = {k: float(self.number(v, line, f"accept.{metric}.{k}"))
                           for k, v in rule.items()}
        return out

    def report_map(self, vary: list[Vary]) -> list[str]:
        report = self.table("report")
        for key in report:
            if key != "map":
                raise self.fail(self.line_of("report", key),
                                f"report.{key}: unknown key; allowed: map")
        axes = report.get("map", [v.key for v in vary[:2]])
        swept = [v.key for v in vary]
        if (not isinstance(axes, list) or len(axes) != 2
                or any(a not in swept for a in axes)):
            if "map" in report:
                raise self.fail(self.line_of("report", "map"), "report.map: expected two "
                                f"swept parameters, from: {', '.join(swept) or '(none)'}")
        return list(axes) if len(axes) == 2 else []

    # -- cases --------------------------------------------------------------------------
    def expand(self, spec: Spec) -> list[dict[str, Any]]:
        grid = [v for v in spec.vary if not v.distribution]
        draws = [v for v in spec.vary if v.distribution]
        rng = np.random.default_rng(spec.seed)
        tasks: list[dict[str, Any]] = []
        seen: set[str] = set()
        for point in itertools.product(*(v.values for v in grid)):
            for _ in range(spec.samples):
                params = dict(zip((v.key for v in grid), point, strict=True))
                params.update({v.key: v.draw(rng) for v in draws})
                task = self.task(spec, len(tasks), params)
                if task["case_hash"] not in seen:  # a repeated grid value is one case
                    seen.add(task["case_hash"])
                    tasks.append(task)
        return tasks

    def task(self, spec: Spec, index: int, params: dict[str, float]) -> dict[str, Any]:
        values = {**spec.fixed, **params}
        cfg = json.loads(json.dumps(spec.base_config))
        wing = json.loads(json.dumps(spec.base_wing))
        args: dict[str, float] = {}
        for key, value in values.items():
            root, _, rest = key.partition(".")
            if root == "scenario":
                args[rest] = value
            else:
                parent, leaf = _resolve(cfg if root == "config" else wing, rest.split("."))
                parent[leaf] = value
        line = next((v.line for v in spec.vary if v.key in params), None)
        shown = ", ".join(f"{k} = {v:g}" for k, v in params.items())
        try:
            config = Config.model_validate(cfg)
            wing = WingParams.model_validate(wing).model_dump(mode="json")
        except ValidationError as exc:
            err = exc.errors()[0]
            where = ".".join(str(k) for k in err["loc"])
            raise self.fail(line, f"case {index} ({shown}): {where}: "
                            f"{err['msg'].removeprefix('Value error, ')}") from None
        try:  # a value pydantic takes but its block refuses: here, not in a worker's case
            check_blocks(config, cfg)
        except BlockBoundError as exc:
            raise self.fail(line, f"case {index} ({shown}): {exc}") from None
        cfg = config.model_dump(mode="json")
        task = {"case": index, "scenario": spec.scenario, "scenario_args": args,
                "config": cfg, "wing": wing, "params": params, "metrics": spec.metrics,
                "accept": spec.accept}
        task["case_hash"] = case_hash(task)
        return task


def case_hash(task: dict[str, Any]) -> str:
    """The content hash of a case: everything that decides its row (not its index or the
    spec it came from, so equal cases of different specs share a cached row)."""
    doc = {"format": FORMAT, "sewt": __version__,
           **{k: task[k] for k in ("scenario", "scenario_args", "config", "wing", "accept")}}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def _resolve(doc: Any, parts: list[str]) -> tuple[Any, Any]:
    """(container, index) of a dotted path; a list element by index or by its `name`."""
    node: Any = doc
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, dict):
            if part not in node:
                raise LookupError(f"no key '{part}'; allowed: {', '.join(node)}")
            index: Any = part
        elif isinstance(node, list):
            names = [e.get("name") for e in node if isinstance(e, dict)]
            if part.isdigit() and int(part) < len(node):
                index = int(part)
            elif part in names:
                index = names.index(part)
            else:
                raise LookupError(f"no element '{part}'; allowed: 0..{len(node) - 1}"
                                  + (f" or {', '.join(map(str, names))}" if names else ""))
        else:
            raise LookupError(f"'{part}' goes below a number")
        if last:
            if isinstance(node[index], dict | list):
                sub = node[index]
                keys = list(sub) if isinstance(sub, dict) else range(len(sub))
                raise LookupError(f"is a table, not a number; allowed below it: "
                                  f"{', '.join(map(str, keys))}")
            return node, index
        node = node[index]
    raise LookupError("empty key")
