"""``RunResult`` and ``Comparison``: the records of many runs, their summaries, and files.

Every record is an array of shape ``(runs, episodes)``; ``Q`` has shape
``(runs, n_states, n_actions)``. A learner's extra series come in two dicts: ``episode_records``
(name -> ``(runs, episodes)``, e.g. planning updates) and, when the run asked for them,
``step_records`` (name -> ``(values (runs, cap), count (runs,), cut (runs,))``: run ``r``'s series
is ``values[r, :count[r]]``, and ``cut[r]`` says the cap stopped it). ``final_state`` (name ->
``(runs, ...)``) holds the arrays the learner and its strategy declare in ``FINAL_STATE`` as they
stood at each run's end: Double Q-learning's two tables, a planner's model, the last traces, a
directed strategy's exploration values. ``save`` writes one ``.npz``
file (arrays stored bit for bit, the metadata as JSON inside it; never pickle), atomically, so a
failed save leaves the old file intact, and ``load`` reads it back equal to the last bit, or
refuses a truncated or foreign file with a ValueError. The archive is written by ``archive_bytes``
with fixed timestamps, order and compression, so the same results give the same bytes; the
measured CPU times and the backend are kept in entries of their own (``volatile_entries``), the
only ones two equal computations may write differently. Files written by ``np.savez_compressed``
(rlbook before this writer, with the backend in the metadata) load as before.
"""

from __future__ import annotations

import io
import json
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.lib.npyio import NpzFile

from .files import atomic_write
from .greedy import first_best

RECORDS = ("steps", "reward", "cpu_time", "updates", "truncated")
ARRAYS = RECORDS + ("Q",)
META = ("agent", "world", "seed", "backend")


@dataclass(eq=False)
class RunResult:
    """Records of ``runs`` independent runs of one agent on one world."""

    steps: np.ndarray
    reward: np.ndarray
    cpu_time: np.ndarray
    updates: np.ndarray
    truncated: np.ndarray
    Q: np.ndarray
    agent: str = ""
    world: str = ""
    seed: int = 0
    backend: str = "numba"
    extra: dict = field(default_factory=dict)
    episode_records: dict = field(default_factory=dict)
    step_records: dict = field(default_factory=dict)
    final_state: dict = field(default_factory=dict)

    @property
    def runs(self) -> int:
        return self.steps.shape[0]

    @property
    def episodes(self) -> int:
        return self.steps.shape[1]

    def mean(self, name: str = "reward", cumulative: bool = False) -> np.ndarray:
        """Mean over runs per episode of a record (optionally accumulated over episodes first)."""
        values = self._record(name)
        return (np.cumsum(values, axis=1) if cumulative else values).mean(axis=0)

    def std(self, name: str = "reward", cumulative: bool = False) -> np.ndarray:
        """Standard deviation over runs per episode (0 for a single run)."""
        values = self._record(name)
        return (np.cumsum(values, axis=1) if cumulative else values).std(axis=0)

    def _record(self, name):
        if name in RECORDS:
            return getattr(self, name).astype(np.float64)
        if name in self.episode_records:
            return np.asarray(self.episode_records[name], dtype=np.float64)
        allowed = ", ".join(RECORDS + tuple(self.episode_records))
        raise ValueError(f"name must be one of {allowed}, got {name!r}")

    def step_series(self, name: str, run: int = 0) -> np.ndarray:
        """One run's per-step series ``name`` (only if the run was made with ``step_records``)."""
        if name not in self.step_records:
            have = ", ".join(self.step_records) or "none (run with step_records=True)"
            raise ValueError(f"no per-step series {name!r}; this result has: {have}")
        values, count, _ = self.step_records[name]
        return values[run, : count[run]]

    def step_series_cut(self, name: str) -> np.ndarray:
        """Per run, whether the per-step buffer's cap cut the series ``name`` short."""
        self.step_series(name)
        return self.step_records[name][2]

    def greedy_policy(self, run: int = 0) -> np.ndarray:
        """The greedy action per state of one run's final Q (lowest index among exact ties)."""
        return first_best(self.Q[run])

    def summary(self) -> dict:
        """Totals per run, averaged: what a results table shows. Deterministic except cpu_time."""
        return {
            "runs": self.runs,
            "episodes": self.episodes,
            "total_reward": float(self.reward.sum(axis=1).mean()),
            "total_steps": float(self.steps.sum(axis=1).mean()),
            "total_updates": float(self.updates.sum(axis=1).mean()),
            "final_steps": float(self.steps[:, -max(1, self.episodes // 10) :].mean()),
            "truncated_episodes": int(self.truncated.sum()),
            "cpu_time": float(self.cpu_time.sum(axis=1).mean()),
        }

    def per_run(self, key: str = "total_reward") -> np.ndarray:
        """One value per run, the independent samples every statistic uses: ``total_reward``,
        ``total_steps``, ``total_updates`` (each run's sum over its episodes) or ``final_steps`` (its
        mean steps per episode over the last tenth of the episodes, at least one)."""
        if key == "final_steps":
            return self.steps[:, -max(1, self.episodes // 10) :].astype(np.float64).mean(axis=1)
        if key.startswith("total_") and key[6:] in RECORDS + tuple(self.episode_records):
            return self._record(key[6:]).sum(axis=1)
        raise ValueError(f"key must be final_steps or total_ followed by a record ({', '.join(RECORDS)}), got {key!r}")

    def curves(self) -> dict:
        """Every per-episode record by name, as the learning-curve panels take them."""
        return {
            "reward": self.reward,
            "steps": self.steps,
            "cpu_time": self.cpu_time,
            "updates": self.updates,
            **self.episode_records,
        }

    def plot(self, label: str | None = None, **kwargs):
        """The thesis's six learning-curve panels (Appendix A) for this agent; returns the Figure.

        Shown or saved as :meth:`Comparison.plot`'s: ``fig.savefig("curves.png")`` writes a file
        with any backend, ``plt.show()`` opens a window (a GUI backend; under Agg, save it)."""
        from .plot import learning_curves

        return learning_curves({label or self.agent: self.curves()}, **kwargs)

    def __eq__(self, other):
        if not isinstance(other, RunResult):
            return NotImplemented
        return (
            all(np.array_equal(getattr(self, a), getattr(other, a)) for a in ARRAYS)
            and all(getattr(self, m) == getattr(other, m) for m in META)
            and self.extra == other.extra
            and _same_arrays(self._extra_arrays(), other._extra_arrays())
        )

    def __repr__(self):
        return (
            f"RunResult(agent={self.agent}, world={self.world!r}, runs={self.runs}, "
            f"episodes={self.episodes}, backend={self.backend!r})"
        )

    # -- files -----------------------------------------------------------------------------------
    def _extra_arrays(self) -> dict:
        arrays = {f"episode/{n}": v for n, v in self.episode_records.items()}
        for n, (values, count, cut) in self.step_records.items():
            arrays |= {f"step/{n}/values": values, f"step/{n}/count": count, f"step/{n}/cut": cut}
        arrays |= {f"final/{n}": v for n, v in self.final_state.items()}
        return arrays

    def _payload(self, prefix=""):
        arrays = {prefix + a: getattr(self, a) for a in ARRAYS}
        arrays |= {prefix + k: v for k, v in self._extra_arrays().items()}
        meta = {m: getattr(self, m) for m in META} | {
            "extra": self.extra,
            "episode_records": list(self.episode_records),
            "step_records": list(self.step_records),
            "final_state": list(self.final_state),
        }
        return arrays, meta

    @classmethod
    def _from_payload(cls, arrays, meta, prefix=""):
        episode = {n: arrays[f"{prefix}episode/{n}"] for n in meta.get("episode_records", [])}
        step = {
            n: tuple(arrays[f"{prefix}step/{n}/{part}"] for part in ("values", "count", "cut"))
            for n in meta.get("step_records", [])
        }
        return cls(
            **{a: arrays[prefix + a] for a in ARRAYS},
            **{m: meta[m] for m in META},
            extra=meta.get("extra", {}),
            episode_records=episode,
            step_records=step,
            final_state={n: arrays[f"{prefix}final/{n}"] for n in meta.get("final_state", [])},
        )

    def save(self, path) -> Path:
        arrays, meta = self._payload()
        return _write(path, arrays, {"kind": "RunResult", **meta})

    @classmethod
    def load(cls, path) -> RunResult:
        arrays, meta = _read(path, "RunResult")
        try:
            return cls._from_payload(arrays, meta)
        except (KeyError, TypeError, ValueError, AttributeError) as error:
            raise ValueError(f"{path} is not a complete RunResult file: {_reason(error)}") from None


class Comparison:
    """Several named RunResults on the same world and seeds: ``cmp["SARSA"]``, ``cmp.plot()``."""

    def __init__(self, results: dict):
        self.results = dict(results)

    def __getitem__(self, name) -> RunResult:
        try:
            return self.results[name]
        except KeyError:
            raise KeyError(f"no agent named {name!r}; the names are {list(self.results)}") from None

    def __iter__(self):
        return iter(self.results)

    def __len__(self):
        return len(self.results)

    def names(self) -> list:
        return list(self.results)

    def items(self):
        return self.results.items()

    def summary(self) -> dict:
        return {name: res.summary() for name, res in self.results.items()}

    def table(self, keys=("total_reward", "total_steps", "final_steps", "total_updates"), *, confidence=0.95) -> str:
        """A plain-text table of the deterministic summaries (safe to print in a notebook): per agent
        the mean over the runs of each per-run value (``RunResult.per_run``) and its t interval."""
        from .stats import _number, interval

        cells = {}
        for name, res in self.results.items():
            row = []
            for k in keys:
                values = res.per_run(k)
                if values.size < 2:
                    row.append(_number(float(values.mean())))
                else:
                    iv = interval(values, confidence=confidence)
                    row.append(f"{_number(iv.mean)} [{_number(iv.low)}, {_number(iv.high)}]")
            cells[name] = row
        width = max(len(n) for n in self.results)
        widths = [max(len(k), *(len(cells[n][i]) for n in cells)) + 2 for i, k in enumerate(keys)]
        lines = [" " * width + "".join(f"{k:>{w}}" for k, w in zip(keys, widths))]
        for name, row in cells.items():
            lines.append(f"{name:<{width}}" + "".join(f"{c:>{w}}" for c, w in zip(row, widths)))
        runs = sorted({res.runs for res in self.results.values()})
        shown = "/".join(str(r) for r in runs)
        if max(runs) >= 2:
            lines.append(f"(mean per run [{confidence:.0%} t interval] over {shown} runs)")
        else:
            lines.append("(one run: no interval)")
        return "\n".join(lines)

    def difference(self, name_a, name_b, metric="reward", episodes=None, *, confidence=0.95, method="welch", seed=0):
        """``rl.stats.difference`` of the two agents' per-run totals of ``metric`` (a record such as
        ``"reward"``, ``"steps"`` or ``"updates"``) over ``episodes`` (None: all of them; a slice
        such as ``slice(-100, None)`` for the last 100): runs are the independent samples. For
        costs (steps, updates) the probability of improvement counts the lower value as the win."""
        a, b = self[name_a], self[name_b]
        chosen = slice(None) if episodes is None else episodes
        if not isinstance(chosen, slice):
            raise TypeError(f"episodes must be a slice (such as slice(-100, None)) or None, got {episodes!r}")
        totals = []
        for name, res in ((name_a, a), (name_b, b)):
            values = res._record(metric)[:, chosen]
            if values.shape[1] == 0:
                raise ValueError(f"episodes={episodes!r} selects no episode of {name!r}'s {res.episodes}")
            totals.append(values.sum(axis=1))
        from .stats import difference

        better = "lower" if metric in ("steps", "updates", "cpu_time", "truncated") else "higher"
        return difference(*totals, confidence=confidence, method=method, seed=seed, better=better)

    def plot(self, **kwargs):
        """The thesis's six learning-curve panels with one line per agent; returns the matplotlib Figure.

        In a notebook the figure shows by itself (end the cell with ``plt.show()`` or a ``;`` so it
        is not shown twice). In a script nothing appears until you save or show it::

            fig = cmp.plot()
            fig.savefig("curves.png", dpi=120)  # a file, with any backend

            import matplotlib.pyplot as plt
            plt.show()                           # a window (needs a GUI backend, not Agg)

        Under a non-interactive backend (Agg, as ``MPLBACKEND=Agg`` sets) ``plt.show()`` cannot
        show anything: save the figure. A script that ends without saving or showing a figure
        rlbook drew gets a one-line note on stderr saying so, instead of nothing.

        ``kwargs`` go to :func:`rlbook.plot.learning_curves` (``panels``, ``spread``, ``smooth``, ...).
        """
        from .plot import learning_curves

        return learning_curves({name: res.curves() for name, res in self.results.items()}, **kwargs)

    def __eq__(self, other):
        if not isinstance(other, Comparison):
            return NotImplemented
        return self.names() == other.names() and all(self[n] == other[n] for n in self.names())

    def __repr__(self):
        return f"Comparison({', '.join(self.results)})"

    def save(self, path) -> Path:
        """Write one .npz file atomically (the same results give the same bytes but for the CPU times
        and the backends, see ``archive_bytes``)."""
        arrays, meta = self.payload()
        return _write(path, arrays, {"kind": "Comparison", **meta})

    @classmethod
    def load(cls, path) -> Comparison:
        arrays, meta = _read(path, "Comparison")
        return cls.from_payload(arrays, meta, path)

    def payload(self) -> tuple:
        """The arrays and the JSON metadata (``names``, ``results``) that a file of these results holds."""
        arrays, metas = {}, []
        for i, res in enumerate(self.results.values()):
            a, m = res._payload(prefix=f"{i}/")
            arrays.update(a)
            metas.append(m)
        return arrays, {"names": self.names(), "results": metas}

    @classmethod
    def from_payload(cls, arrays, meta, path="the file") -> Comparison:
        """The Comparison of ``payload()``'s arrays and metadata; a ValueError if they are incomplete."""
        try:
            return cls(
                {
                    name: RunResult._from_payload(arrays, m, prefix=f"{i}/")
                    for i, (name, m) in enumerate(zip(meta["names"], meta["results"], strict=True))
                }
            )
        except (KeyError, TypeError, ValueError, AttributeError) as error:
            raise ValueError(f"{path} is not a complete Comparison file: {_reason(error)}") from None


def _same_arrays(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def _npz_path(path) -> Path:
    path = Path(path)
    return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")


# Zip entries get this timestamp (the earliest a zip can hold), so the same results give the same
# bytes whenever they are saved; np.savez would stamp each entry with the time of the save.
ZIP_DATE = (1980, 1, 1, 0, 0, 0)
# Entries whose content differs between two saves of the same computation: the measured CPU time and
# the backend that ran it. They are written last, so every other entry can be compared byte for byte.
VOLATILE_ENTRY = "volatile"


def volatile_entries(names) -> list:
    """Of an archive's entry names, those that may differ between two equal computations: the CPU
    times (``cpu_time.npy``, ``0/cpu_time.npy``, ...) and the backend metadata (``volatile.npy``)."""
    return [n for n in names if n.removesuffix(".npy").rsplit("/", 1)[-1] in ("cpu_time", VOLATILE_ENTRY)]


def archive_bytes(arrays: dict, meta: dict, volatile: dict | None = None) -> bytes:
    """The bytes of an rlbook archive: an .npz (``np.load`` reads it) with one ``.npy`` entry per
    array, the metadata as a JSON string entry ``meta``, and the ``volatile`` metadata (the
    backend) as a JSON entry of its own. Deterministic: fixed entry order (the metadata, the arrays
    as given, then the CPU times and the volatile entry), fixed timestamps and compression, and JSON
    with sorted keys. Never pickle: an object array is refused."""
    stable = [(k, v) for k, v in arrays.items() if not volatile_entries([k])]
    measured = [(k, v) for k, v in arrays.items() if volatile_entries([k])]
    entries = [("meta", np.array(json.dumps(meta, sort_keys=True)))] + stable + measured
    entries.append((VOLATILE_ENTRY, np.array(json.dumps(volatile or {}, sort_keys=True))))
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, value in entries:
            array = np.asarray(value)
            if array.dtype.hasobject:
                raise TypeError(f"entry {name!r} holds Python objects; rlbook files hold numbers and text only")
            npy = io.BytesIO()
            np.lib.format.write_array(npy, array, allow_pickle=False)
            info = zipfile.ZipInfo(name + ".npy", date_time=ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3  # the same bytes on every platform
            info.external_attr = 0o644 << 16
            archive.writestr(info, npy.getvalue(), compresslevel=6)
    return buffer.getvalue()


def write_archive(path, arrays, meta, volatile=None) -> Path:
    """One .npz archive (``archive_bytes``), written atomically (``rlbook/files.py``): a failed save
    keeps the old file."""
    path = _npz_path(path)
    atomic_write(path, lambda f: f.write(archive_bytes(arrays, meta, volatile)))
    return path


def _write(path, arrays, meta) -> Path:
    # The backend says where the results were computed, not what they are: it goes to the volatile
    # entry, out of the part that two equal computations must write byte for byte.
    meta = dict(meta)
    if isinstance(meta.get("results"), list):  # a Comparison (or a session): one backend per result
        volatile = {"backends": [m["backend"] for m in meta["results"]]}
        meta["results"] = [{k: v for k, v in m.items() if k != "backend"} for m in meta["results"]]
    else:
        volatile = {"backend": meta.pop("backend")}
    return write_archive(path, arrays, meta, volatile)


def _merge_volatile(meta, volatile):
    """Put the backend(s) of the volatile entry back into the metadata (files written before the
    volatile entry existed have them in the metadata already)."""
    if not isinstance(volatile, dict):
        raise ValueError(f"the volatile entry must be a JSON object, got {type(volatile).__name__}")
    if "backend" in volatile:
        meta["backend"] = volatile["backend"]
    if "backends" in volatile:
        results = meta.get("results")
        if not isinstance(results, list) or len(results) != len(volatile["backends"]):
            raise ValueError("the volatile entry names a backend per result, but the results do not match")
        for m, backend in zip(results, volatile["backends"], strict=True):
            if isinstance(m, dict):
                m["backend"] = backend
    return meta


def _reason(error) -> str:
    return f"missing {error}" if isinstance(error, KeyError) else str(error)


def _read(path, kind):
    """The arrays and metadata of a result file; a ValueError for a truncated or foreign file."""
    path = _npz_path(path)
    try:
        data = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
        why = "it is not an .npz archive" if "pickle" in str(error) else error  # never suggest unpickling
        raise ValueError(f"{path} is not a result file of rlbook (a complete .npz archive): {why}") from None
    if not isinstance(data, NpzFile):
        raise ValueError(f"{path} holds a single array, not a result file of rlbook (an .npz archive)")
    with data:
        try:
            meta = json.loads(str(data["meta"]))
            volatile = json.loads(str(data[VOLATILE_ENTRY])) if VOLATILE_ENTRY in data.files else {}
            arrays = {k: data[k] for k in data.files if k not in ("meta", VOLATILE_ENTRY)}
        except KeyError:
            raise ValueError(
                f"{path} is an .npz archive but not a result file of rlbook (it has no metadata)"
            ) from None
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as error:
            if "pickle" in str(error):  # never suggest unpickling: that runs code from the file
                raise ValueError(
                    f"{path} is not a result file of rlbook: it holds Python objects, which rlbook never loads"
                ) from None
            raise ValueError(f"{path} is damaged or truncated: {error}") from None
    if isinstance(meta, dict):
        try:
            meta = _merge_volatile(meta, volatile)
        except ValueError as error:
            raise ValueError(f"{path} is not a consistent result file of rlbook: {error}") from None
    if not isinstance(meta, dict) or meta.get("kind") != kind:
        found = meta.get("kind") if isinstance(meta, dict) else type(meta).__name__
        raise ValueError(f"{path} holds a {found}, not a {kind}")
    return arrays, meta
