"""Sweeps: many variants of one scenario, run in Rust batches, kept in a resumable
Parquet store, on this machine or on any ``concurrent.futures``-style executor (a Dask
``distributed.Client`` included).

    df = railcrash.sweep(scenario, vary={"couplers.buckling_force": [4e6, 4.5e6, 5e6],
                                         "speed": [5.0, 6.9]}, store="sweep.parquet")

A varied field is named by its dotted path in the scenario (``speed``,
``train.cars[1].rear_sides.right``) or by a shortcut: ``cars[i].…`` and ``interfaces[i].…``
for the train's, ``cars.…`` and ``interfaces.…`` for every car and interface, and
``couplers.…`` for every coupler (its law's parameter if the law has it, else the
coupler's own: ``couplers.buckling_force``, ``couplers.length``). ``with_values`` sets
such paths once, outside a sweep. Needs the ``sweep`` extra (pandas, pyarrow, tqdm).
"""

from __future__ import annotations

import difflib
import fnmatch
import hashlib
import itertools
import json
import os
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._io import access, make_dir, read_text, write_text_atomic
from .errors import ScenarioError, StoreMismatch
from .scenario import Scenario
from .summary_types import Summary as SummaryDict

__all__ = [
    "sweep",
    "resolve_path",
    "with_values",
    "with_variant",
    "run_variants",
    "Variant",
    "VariantRun",
    "design",
    "run_table",
]

_PART = re.compile(r"^part-(\d{6})\.parquet$")
_GLOB = re.compile(r"[*?]")
META = "_sweep.json"
"""The sweep's definition in its store, beside the parts."""


# --- paths -------------------------------------------------------------------------------
def _leaves(tree: Any, prefix: str = "") -> Iterable[str]:
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _leaves(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(tree, (list, tuple)):
        for i, v in enumerate(tree):
            yield from _leaves(v, f"{prefix}[{i}]")
    else:
        yield prefix


def _parts(path: str) -> list[str | int]:
    return [int(p[1:-1]) if p.startswith("[") else p for p in re.findall(r"[^.\[\]]+|\[\d+\]", path)]


def _get(tree: Any, path: str) -> Any:
    node = tree
    for part in _parts(path):
        if isinstance(part, int):
            if not isinstance(node, (list, tuple)) or part >= len(node):
                raise KeyError(path)
        elif not isinstance(node, dict) or part not in node:
            raise KeyError(path)
        node = node[part]
    return node


def _set(tree: Any, path: str, value: Any) -> None:
    *parents, last = _parts(path)
    node = tree
    for part in parents:
        if isinstance(node[part], tuple):  # a point of a curve: set one of its numbers
            node[part] = list(node[part])
        node = node[part]
    node[last] = value


def resolve_path(spec: Mapping[str, Any], path: str, field: str = "vary") -> list[str]:
    """The concrete field paths a user path sets (a shortcut may stand for several);
    ``field`` names the argument in errors."""
    if path.startswith(("cars[", "interfaces[", "front[")):
        path = "train." + path
    if path.startswith("couplers."):
        rest = path.removeprefix("couplers.")
        out = []
        for i, itf in enumerate(spec["train"]["interfaces"]):
            law = itf["coupler"]["law"]
            where = "coupler.law" if rest.split(".")[0] in law else "coupler"
            out.append(f"train.interfaces[{i}].{where}.{rest}")
    elif path.startswith(("cars.", "interfaces.")):
        group, rest = path.split(".", 1)
        out = [f"train.{group}[{i}].{rest}" for i in range(len(spec["train"][group]))]
    else:
        out = [path]
    for p in out:
        try:
            value = _get(spec, p)
        except KeyError:
            close = difflib.get_close_matches(p, list(_leaves(spec)), n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ScenarioError(f"{field} = {path!r}: expected a field path of the scenario{hint}") from None
        if isinstance(value, (dict, list, tuple)) or isinstance(value, (str, bool)):
            raise ScenarioError(f"{field} = {path!r}: expected a path to a number, not to {type(value).__name__}")
    return out


def with_values(scenario: Scenario, values: Mapping[str, float], field: str = "set") -> Scenario:
    """``scenario`` with each field path in ``values`` (the sweep's paths and shortcuts,
    e.g. ``vehicle.yaw_hinge.limit_angle``, ``interfaces.end_gap``) set to its number (SI),
    validated again as a whole."""
    if not values:
        return scenario
    spec = scenario.to_spec()
    for path, value in values.items():
        for p in resolve_path(spec, path, field):
            _set(spec, p, float(value))
    return Scenario.parse(spec)


Variant = Mapping[str, Any]
"""A structured variant: field paths of the scenario (concrete ones, as ``resolve_path``
gives them) set to any value: a number (SI), a table or a list (plain data, or railcrash
objects such as ``Imperfection`` or laws), or None (an optional field unset)."""


def _plain(value: Any) -> Any:
    """``value`` as the plain data a scenario's spec holds (numpy arrays and scalars as
    lists and Python numbers)."""
    if hasattr(value, "model_dump"):
        return value.model_dump(mode="python")
    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _variant_spec(spec: dict[str, Any], variant: Variant, field: str) -> dict[str, Any]:
    for path, value in variant.items():
        try:
            _get(spec, path)
        except KeyError:
            raise ScenarioError(f"{field}[{path!r}]: expected a field path of the scenario") from None
        _set(spec, path, _plain(value))
    return spec


def with_variant(scenario: Scenario, variant: Variant, field: str = "variant") -> Scenario:
    """``scenario`` with each field path of ``variant`` set to its value (see ``Variant``),
    validated again as a whole: the scenario ``run_variants`` runs for it."""
    if not variant:
        return scenario
    return Scenario.parse(_variant_spec(scenario.to_spec(), variant, field))


@dataclass(frozen=True)
class VariantRun:
    """How one structured variant ran (``run_variants``)."""

    status: str
    """"ok"; the outcome that ended it early with its result ("crushed_through",
    "bodies_overlap", …); or "invalid", "diverged", "cancelled", "failed" (a bug)."""
    message: str
    """Why it stopped or failed, naming the field or element and the time ("" if ok)."""
    summary: SummaryDict | None
    """Its summary (``Result.summary()``'s), None when it did not complete."""

    @property
    def error(self) -> str | None:
        """``"status: message"`` when the run did not complete, else None."""
        return None if self.summary is not None else f"{self.status}: {self.message}"


def run_variants(variants: Sequence[tuple[Scenario, Variant]], threads: int = 0) -> list[VariantRun]:
    """Run each ``(base scenario, variant)`` in one Rust batch on ``threads`` workers (0: one
    per core), without the GIL; Ctrl-C stops it between runs. Each variant is set, read and
    validated in Rust (as ``with_variant`` would in Python) and its summary computed there;
    one that is refused, diverges or fails records why and the others complete. The results
    are bit-identical to ``run(with_variant(base, variant)).summary()`` for any thread
    count, and come back in order."""
    bases: list[Scenario] = []
    index: dict[int, int] = {}  # a base's id: its place in ``bases`` (each sent once)
    jobs = []
    for base, variant in variants:
        if not isinstance(base, Scenario):
            raise ScenarioError(f"variants: base = {type(base).__name__}: expected a railcrash.Scenario")
        i = index.setdefault(id(base), len(bases))
        if i == len(bases):
            bases.append(base)
        jobs.append((i, {path: _plain(value) for path, value in variant.items()}))
    done = _core.run_variants([b.to_spec() for b in bases], jobs, threads)
    return [VariantRun(status, message, None if sm is None else sm.to_dict()) for status, message, sm in done]


# --- designs -----------------------------------------------------------------------------
def design(
    vary: Mapping[str, Any], method: str = "grid", samples: int | None = None, seed: int = 0
) -> tuple[list[str], np.ndarray]:
    """The table of inputs (one row per run) for ``vary``: ``grid`` (every combination of
    the given values), ``list`` (the given sequences zipped), ``random`` or ``lhs``
    (``samples`` uniform or Latin-hypercube draws within each (low, high), reproducible
    by ``seed``)."""
    names = list(vary)
    if not names:
        raise ScenarioError("vary = {}: expected at least one field to vary")

    def numbers(n: str) -> np.ndarray:
        try:
            values = np.atleast_1d(np.asarray(vary[n], dtype=float))
        except (TypeError, ValueError):
            raise ScenarioError(f"vary[{n!r}] = {vary[n]!r}: expected numbers (SI)") from None
        if values.size == 0:
            raise ScenarioError(f"vary[{n!r}] = {vary[n]!r}: expected at least one value")
        if not np.all(np.isfinite(values)):
            raise ScenarioError(f"vary[{n!r}] = {vary[n]!r}: expected finite numbers (SI), not nan or inf")
        return values

    if method == "grid":
        axes = [numbers(n) for n in names]
        table = np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, len(names))
    elif method == "list":
        cols = [numbers(n) for n in names]
        if len({len(c) for c in cols}) != 1:
            raise ScenarioError(
                f"vary = lists of lengths {[len(c) for c in cols]}: expected equal lengths (method='list')"
            )
        table = np.column_stack(cols)
    elif method in ("random", "lhs"):
        if not samples or samples < 1:
            raise ScenarioError(f"samples = {samples!r}: expected a positive number of runs (method={method!r})")
        bounds = []
        for n in names:
            b = vary[n]
            if not (isinstance(b, (tuple, list)) and len(b) == 2):
                raise ScenarioError(f"vary[{n!r}] = {b!r}: expected (low, high) for method={method!r}")
            lo_hi = (float(b[0]), float(b[1]))
            if not all(np.isfinite(lo_hi)):
                raise ScenarioError(f"vary[{n!r}] = {b!r}: expected finite bounds (SI), not nan or inf")
            bounds.append(lo_hi)
        rng = np.random.default_rng(seed)
        if method == "random":
            u = rng.random((samples, len(names)))
        else:
            # One draw in each of `samples` equal strata per input, strata shuffled per input.
            u = (
                np.column_stack([rng.permutation(samples) for _ in names]) + rng.random((samples, len(names)))
            ) / samples
        lo = np.array([b[0] for b in bounds])
        hi = np.array([b[1] for b in bounds])
        table = lo + u * (hi - lo)
    else:
        raise ScenarioError(f"method = {method!r}: expected one of 'grid', 'list', 'random', 'lhs'")
    return names, np.ascontiguousarray(table, dtype=float)


# --- running -----------------------------------------------------------------------------
def run_table(
    spec: dict[str, Any],
    paths: list[str],
    values: np.ndarray,
    threads: int = 0,
    channels: Sequence[str] = (),
    every: int = 1,
    columns: Sequence[str] = (),
) -> dict[str, Any]:
    """One Rust batch call: every row of ``values`` (columns = ``paths``) as a variant of
    ``spec``, keeping ``channels`` every ``every``-th sample and the summary fields named
    by ``columns`` (their paths) beside the engine's own. Module-level and plain data in
    and out, so executors can ship it."""
    values = np.ascontiguousarray(values, dtype=float)
    return _core.run_batch(spec, paths, values, threads, list(channels), every, columns=list(columns))


def _expand(spec: dict[str, Any], names: list[str], table: np.ndarray) -> tuple[list[str], np.ndarray]:
    paths: list[str] = []
    cols: list[int] = []
    for j, n in enumerate(names):
        for p in resolve_path(spec, n):
            if p in paths:
                other = names[cols[paths.index(p)]]
                raise ScenarioError(
                    f"vary = {n!r}: it sets {p}, which {other!r} sets too; expected each field varied once"
                )
            paths.append(p)
            cols.append(j)
    return paths, np.ascontiguousarray(table[:, cols])


def _check_grid(
    spec: dict[str, Any], names: list[str], table: np.ndarray, paths: list[str], values: np.ndarray, threads: int
) -> None:
    """Every variant read and built in Rust (not run) before the first run: the invalid
    ones refused in one message, each with its inputs and the rule it breaks."""
    problems = _core.check_batch(spec, paths, values, threads)
    bad = [i for i, p in enumerate(problems) if p is not None]
    if not bad:
        return
    lines = []
    for i in bad[:10]:
        inputs = ", ".join(f"{n}={v:g}" for n, v in zip(names, table[i], strict=True))
        lines.append(f"  run {i} ({inputs}): {problems[i]}")
    more = f"\n  ... and {len(bad) - 10} more" if len(bad) > 10 else ""
    raise ScenarioError(
        f"vary: {len(bad)} of {len(table)} variants are invalid, refused before the first run "
        f"(on_invalid='skip' runs the others and records these as invalid):\n" + "\n".join(lines) + more
    )


def _frame(run0: int, names: list[str], inputs: np.ndarray, out: dict[str, Any], keep: list[int]) -> Any:
    import pandas as pd

    data: dict[str, Any] = {"run": np.arange(run0, run0 + len(inputs), dtype=np.int64)}
    for j, n in enumerate(names):
        data[n] = inputs[:, j]
    from .result import COUPLER_STAGES

    metrics = np.asarray(out["metrics"])
    for k in keep:
        name = out["names"][k]
        col = metrics[:, k]
        if name.endswith(".stage_reached"):  # the stage by its name, as summaries give it
            data[name] = pd.array([COUPLER_STAGES.get(int(x)) if np.isfinite(x) else None for x in col], "string")
        elif out["units"][k] == _core.VERDICT_UNIT:  # True/False, <NA> for a run that failed
            data[name] = pd.array([bool(x) if np.isfinite(x) else None for x in col], "boolean")
        else:
            data[name] = col
    for i, name in enumerate(out.get("kept_names", [])):
        data[f"channel:{name}"] = [run[i] if run else np.array([]) for run in out["channels"]]
    data["status"] = list(out["status"])
    data["message"] = list(out["message"])
    return pd.DataFrame(data)


class _Store:
    """A folder of Parquet parts, one per chunk, written atomically, with the sweep's
    definition beside them so that a different sweep is refused."""

    def __init__(self, path: str | os.PathLike[str], definition: dict[str, Any]) -> None:
        self.dir = Path(path)
        self.key = hashlib.sha256(json.dumps(definition, sort_keys=True).encode()).hexdigest()
        # The definition's name starts with "_": pandas and pyarrow.dataset read the folder
        # as its parts alone (they pass over names that start with "_" or ".").
        meta = self.dir / META
        old_meta = self.dir / "sweep.json"
        if not meta.exists() and old_meta.exists():  # a store written before the rename
            with access(meta):
                os.replace(old_meta, meta)
        if meta.exists():
            old = json.loads(read_text(meta))
            if old.get("key") != self.key:
                raise StoreMismatch(
                    f"store = {str(self.dir)!r}: it holds a different sweep (another scenario, inputs, metrics or "
                    "chunking); use a new store or delete this one"
                )
        else:
            with access(self.dir):
                used = self.dir.exists() and any(self.dir.iterdir())
            if used:
                raise StoreMismatch(f"store = {str(self.dir)!r}: expected a new folder or one made by railcrash.sweep")
            make_dir(self.dir)
            write_text_atomic(meta, json.dumps({"key": self.key, "definition": definition}, indent=1))

    def done(self) -> set[int]:
        return {int(m[1]) for p in self.dir.iterdir() if (m := _PART.match(p.name))}

    def write(self, chunk: int, frame: Any) -> None:
        final = self.dir / f"part-{chunk:06d}.parquet"
        tmp = self.dir / f".part-{chunk:06d}.{os.getpid()}.tmp"
        with access(final):
            frame.to_parquet(tmp, index=False)
            os.replace(tmp, final)

    def read(self) -> Any:
        import pandas as pd

        parts = sorted(p for p in self.dir.iterdir() if _PART.match(p.name))
        if not parts:
            return pd.DataFrame()
        return pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True).sort_values("run", ignore_index=True)


def _is_dask(executor: Any) -> bool:
    return type(executor).__module__.split(".")[0] == "distributed"


def sweep(
    scenario: Scenario,
    vary: Mapping[str, Any],
    *,
    method: str = "grid",
    samples: int | None = None,
    seed: int = 0,
    metrics: Sequence[str] | None = None,
    store: str | os.PathLike[str] | None = None,
    chunk_size: int | None = None,
    threads: int = 0,
    executor: Any = None,
    progress: bool | None = None,
    channels: Sequence[str] | None = None,
    channel_every: int = 10,
    on_invalid: str = "refuse",
) -> Any:
    """Run ``scenario`` varied by ``vary`` (see :func:`design`); return a pandas DataFrame
    with one row per run: ``run``, the varied inputs, the kept metrics (SI; names like
    ``couplers.M1-M2.max_force``, ``wheelsets.M2-B1-W1.max_lift``) and ``status`` /
    ``message`` (a failed run records why; the others complete).

    ``metrics``: glob patterns of the metric names to keep (default all), or any field of
    the run's summary by its path (keys by dots, a list's item by its name or ``[i]``:
    ``cars.M1.max_deceleration_cfc60``, ``en15227.survival_space.M1.front.intrusion``).
    The default columns include each EN 15227 criterion's verdict (``en15227.passed``,
    ``en15227.decelerations.<car>.passed``, ``en15227.survival_space.<end>.passed``, True
    or False), each car's mean deceleration, each end's crush and the energy each unit and
    car absorbed (``energy.by_unit.units[0].cars.M1.absorbed``); their names are paths too. ``store``: a
    folder of Parquet parts written as chunks finish; rerunning the same sweep computes
    only the missing chunks. ``threads``: rayon workers per batch (0: one per core).
    ``executor``: anything with ``submit`` (``concurrent.futures`` executors, a Dask
    ``distributed.Client``) to run the chunks elsewhere. ``channels``: time channels to
    keep per run (names as in ``Result.channels``, e.g. ``force:M1-M2``, ``time``), every
    ``channel_every``-th sample, in columns ``channel:<name>`` holding arrays.

    ``on_invalid``: every variant is read and built (not run) before the first run, and a
    sweep with invalid variants is refused, listing them and the rule each breaks
    (``"refuse"``); ``"skip"`` runs the others and records those with ``status =
    "invalid"``. Outcomes such as ``crushed_through`` are results, not failures.
    """
    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"scenario = {type(scenario).__name__}: expected a railcrash.Scenario")
    spec = scenario.to_spec()
    names, table = design(vary, method, samples, seed)
    paths, values = _expand(spec, names, table)
    patterns = list(metrics) if metrics else ["*"]
    header = _core.run_batch(spec, [], np.zeros((0, 0)), 1)
    # A name the engine's table lacks, with no wildcard in it, is a summary field asked
    # for by its path (``cars.M1.max_deceleration_cfc60``): the core checks and reads it.
    columns = [p for p in patterns if not _GLOB.search(p) and p not in header["names"]]
    if columns:  # the table again, with them (each call lists the columns from a probe run)
        header = _core.run_batch(spec, [], np.zeros((0, 0)), 1, columns=columns)
    all_names: list[str] = list(header["names"])
    units = dict(zip(all_names, header["units"], strict=True))
    keep = [k for k, n in enumerate(all_names) if any(fnmatch.fnmatchcase(n, p) for p in patterns)]
    if not keep:
        raise ScenarioError(f"metrics = {patterns!r}: no metric matches; there are e.g. {all_names[:4]}")
    kept_channels = list(channels or [])
    if channel_every < 1:
        raise ScenarioError(f"channel_every = {channel_every}: expected a positive number of samples")
    if not isinstance(threads, int) or threads < 0:
        raise ScenarioError(f"threads = {threads!r}: expected a number of workers, 0 (one per core) or more")
    if on_invalid not in ("refuse", "skip"):
        raise ScenarioError(f"on_invalid = {on_invalid!r}: expected 'refuse' or 'skip'")
    if on_invalid == "refuse":
        _check_grid(spec, names, table, paths, values, threads)
    n = len(values)
    size = chunk_size or _stored_chunk_size(store) or default_chunk_size(n, scenario.model)
    chunks = [(c, c * size, min(n, (c + 1) * size)) for c in range((n + size - 1) // size)]
    db = None
    if store is not None:
        definition = {
            "scenario": spec,
            "inputs": names,
            "paths": paths,
            "table": table.tolist(),
            "metrics": [all_names[k] for k in keep],
            "chunk_size": size,
            "channels": kept_channels,
            "channel_every": channel_every,
        }
        db = _Store(store, definition)
        done = db.done()
        chunks = [c for c in chunks if c[0] not in done]
    frames: list[Any] = []
    bar = _progress(len(chunks), n, progress, done=n - sum(b - a for _, a, b in chunks))

    def finish(chunk: tuple[int, int, int], out: dict[str, Any]) -> None:
        c, a, b = chunk
        out = {**out, "kept_names": kept_channels}
        frame = _frame(a, names, table[a:b], out, keep)
        if db is not None:
            db.write(c, frame)
        else:
            frames.append(frame)
        bar(b - a)

    try:
        if executor is None:
            for chunk in chunks:
                _, a, b = chunk
                finish(chunk, run_table(spec, paths, values[a:b], threads, kept_channels, channel_every, columns))
        else:
            futures = {
                executor.submit(run_table, spec, paths, values[a:b], threads, kept_channels, channel_every, columns): (
                    c,
                    a,
                    b,
                )
                for c, a, b in chunks
            }
            completed: Callable[[list[Any]], Iterable[Any]]
            if _is_dask(executor):
                from distributed import as_completed as completed
            else:
                from concurrent.futures import as_completed

                completed = as_completed
            for fut in completed(list(futures)):
                finish(futures[fut], fut.result())
    finally:
        bar(None)
    if db is not None:
        return _with_units(db.read(), units)
    import pandas as pd

    if not frames:
        return pd.DataFrame()
    return _with_units(pd.concat(frames, ignore_index=True).sort_values("run", ignore_index=True), units)


def _with_units(df: Any, units: dict[str, str]) -> Any:
    """``df`` with ``attrs['units']`` naming each metric column's unit (as the core's table
    declares it beside the column; the varied inputs are SI; verdicts are True/False and
    ``*.stage_reached`` holds the stage's name) and ``attrs['stages']`` the coupler stage
    names by number."""
    from .result import COUPLER_STAGES

    shown = {_core.VERDICT_UNIT: "verdict (True/False)", _core.STAGE_UNIT: "stage name"}
    df.attrs["units"] = {c: shown.get(units[c], units[c]) for c in df.columns if c in units}
    df.attrs["stages"] = dict(COUPLER_STAGES)
    return df


def default_chunk_size(n_runs: int, model: str) -> int:
    """Runs per chunk: about a hundredth of the sweep, so that the progress bar and the
    store move in steps of about 1 %, within bounds that keep each chunk worth a batch
    (at least 100 1D runs, about 0.3 s; at least 16 3D runs, about 0.15 s on two cores,
    each batch's probe and frame a few per cent of it and its last runs' idle cores
    fewer) and a lost chunk cheap (at most 2000 1D runs or 50 3D runs). The size depends
    only on the sweep, so a rerun resumes."""
    low, high = (16, 50) if model == "multibody" else (100, 2000)
    return max(low, min(high, -(-n_runs // 100)))


def _stored_chunk_size(store: str | os.PathLike[str] | None) -> int | None:
    """The chunk size a store was written with (None: no store yet), so that a rerun
    resumes in its chunks even where the default has changed since."""
    if store is None or not (Path(store) / META).is_file():
        return None
    try:
        size = json.loads(read_text(Path(store) / META))["definition"]["chunk_size"]
    except (KeyError, TypeError, ValueError):
        return None  # not a store's definition: _Store says why
    return int(size) if isinstance(size, int) and size > 0 else None


def _progress(n_chunks: int, n_runs: int, show: bool | None, done: int = 0) -> Callable[[int | None], None]:
    """A tqdm bar over runs (shown for long sweeps unless ``show`` is False), starting at
    the ``done`` runs a resumed store already holds."""
    if show is False or (show is None and n_chunks < 2):
        return lambda k: None
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm comes with the sweep extra
        return lambda k: None
    bar = tqdm(total=n_runs, initial=done, unit="run", desc="railcrash sweep")

    def update(k: int | None) -> None:
        if k is None:
            bar.close()
        else:
            bar.update(k)

    return update
