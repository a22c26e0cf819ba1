"""railimpact: freight-car coupling impacts, the lockstep kernel called in-process.

A :class:`Study` is read from a TOML file or string with ``--set``-style overrides. It evaluates
tables of cases (a 2-D float64 numpy array with named columns, a dict of arrays, or any object
with the Arrow PyCapsule interface: a pyarrow Table, a polars or pandas >= 2.2 DataFrame) into the
columns of ``railimpact eval`` (inputs, every output, ``status``), returned as a :class:`Table`
that pyarrow, polars and pandas read without a copy. :meth:`Study.evaluate_array` is the fast
path, numpy array in, numpy array out. :meth:`Study.run`, :meth:`Study.rare` and
:meth:`Study.sensitivity` are the command line's workflows. Adapters: ``railimpact.openturns``
and ``railimpact.salib``.

Values are in the study file's units (``mass_t`` in tonnes, ``speed_kmh`` in km/h, slips in m,
forces in N): every name carries its unit. The interpreter's lock is released while the kernel
runs; Ctrl-C stops an evaluation within a second. Bad input raises :class:`RailimpactError` (a
``ValueError``) with the command line's one-line message; a case that fails numerically is a
``status`` in the table, not an exception.
"""

from __future__ import annotations

import numbers
import operator
import os
import re
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator, Mapping, Sequence, Union

from . import _native
from ._native import RailimpactError, Table, read_table, status_names

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

__all__ = [
    "Param",
    "RailimpactError",
    "Study",
    "Table",
    "read_table",
    "status_names",
    "__version__",
]

__version__: str = _native.__version__

PathLike = Union[str, "os.PathLike[str]"]

# Checks of the arguments, before the native module sees them: a bad argument is a
# RailimpactError naming the Python keyword (never an OverflowError of a negative count, nor a
# TypeError of a string where a number belongs), and numbers given as text are refused on every
# path, as the Arrow path refuses a text column.

_COUNT_MAX = 2**63 - 1
_SEED_MAX = 2**64 - 1


def _count(name: str, value: Any, minimum: int, maximum: int = _COUNT_MAX, between: bool = False) -> int:
    """An integer argument (a Python or numpy integer, not a bool) within [minimum, maximum]
    (``between``: the refusal says both bounds, as the command line's does)."""
    if isinstance(value, bool):
        raise RailimpactError(f"{name}={value!r}: must be an integer")
    try:
        v = operator.index(value)
    except TypeError:
        raise RailimpactError(f"{name}={value!r}: must be an integer") from None
    if between and not minimum <= v <= maximum:
        raise RailimpactError(f"{name}={v}: must be between {minimum} and {maximum}")
    if v < minimum:
        raise RailimpactError(f"{name}={v}: must be >= {minimum}")
    if v > maximum:
        raise RailimpactError(f"{name}={v}: must be <= {maximum}")
    return v


def _seed(value: Any) -> int:
    return _count("seed", value, 0, _SEED_MAX)


def _threads(name: str, value: Any) -> int | None:
    """A thread count (``None``: every core), checked as ``--threads`` is."""
    return None if value is None else _count(name, value, 1, _native.MAX_THREADS)


def _real(name: str, value: Any) -> float:
    """A real-number argument (int, float or numpy scalar; not text, not a bool)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise RailimpactError(f"{name}={value!r}: must be a number")
    return float(value)


def _text(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise RailimpactError(f"{name}={value!r}: must be a string")
    return value


def _names(name: str, value: Any) -> list[str]:
    """A sequence of names (a single string is refused: it would be read as its characters)."""
    if isinstance(value, (str, bytes)):
        raise RailimpactError(f"{name}={value!r}: give a list of names, not one string")
    try:
        items = list(value)
    except TypeError:
        raise RailimpactError(f"{name}={value!r}: must be a list of names") from None
    for v in items:
        if not isinstance(v, str):
            raise RailimpactError(f"{name}: {v!r} is not a string")
    return items


def _overrides(value: Any) -> list[str]:
    if isinstance(value, (str, bytes)):
        raise RailimpactError(f"set={value!r}: give a list of NAME=VALUE strings, not one string")
    return _names("set", value)


def _path(name: str, value: Any) -> str:
    try:
        return os.fspath(value)
    except TypeError:
        raise RailimpactError(f"{name}={value!r}: must be a path (a str or os.PathLike)") from None


def _thresholds(value: Mapping[str, float] | None) -> list[tuple[str, float]]:
    if value is None:
        return []
    if not isinstance(value, Mapping):
        raise RailimpactError(f"thresholds={value!r}: must be a dict of output name to value")
    out = []
    for k, v in value.items():
        out.append((_text("thresholds key", k), _real(f"thresholds[{k!r}]", v)))
    return out


def _shard(value: Any) -> tuple[int, int] | None:
    if value is None:
        return None
    bad = RailimpactError(f"shard={value!r}: must be (K, M) with 1 <= K <= M")
    if isinstance(value, (str, bytes)):
        raise bad
    try:
        k, m = value
        k, m = _count("shard", k, 1), _count("shard", m, 1)
    except (TypeError, ValueError):
        raise bad from None
    if k > m:
        raise bad
    return k, m


def _numbers(a: Any, name: str, column: str) -> Any:
    """``a`` as a float64 numpy array, refusing what is not numbers: text (numeric or not),
    booleans, objects, complex numbers, ragged lists. ``name`` is the argument, ``column`` the
    column the refusal names."""
    import numpy as np

    try:
        arr = np.asarray(a)
    except (ValueError, TypeError) as e:
        raise RailimpactError(f"{name}: not an array of numbers ({e})") from None
    if arr.dtype.kind not in "iuf":
        kind = f"{arr.dtype} (text)" if _has_text(arr) else str(arr.dtype)
        raise RailimpactError(f"{name}: column `{column}` has type {kind}, expected a number")
    return arr.astype(np.float64, copy=False)


def _has_text(arr: Any) -> bool:
    if arr.dtype.kind in "US":
        return True
    return any(isinstance(v, (str, bytes)) for v in arr.flat)


# The command line's option names in the library's messages, and the keywords that stand for
# them in the workflows' signatures.
_KEYWORDS = {
    "samples": "samples",
    "seed": "seed",
    "shard": "shard",
    "target-cov": "target_cov",
    "level": "level",
    "threads": "threads",
    "bootstrap": "bootstrap",
    "quantity": "quantity",
    "per-level": "per_level",
    "p0": "p0",
    "max-levels": "max_levels",
    "max-undecided-share": "max_undecided_share",
    "set": "set",
}
_OPTION = re.compile(r"--([a-z][a-z0-9-]*)(?: ([^\s,;()]+))?")
_NUMBER = re.compile(r"[-+]?(?:\d|\.\d|inf|nan)", re.I)


def _keywords(text: str, threshold: str) -> str:
    """``text`` with the command line's options (``--samples 0``) named as the Python keywords
    (``samples=0``). ``threshold`` is the keyword of ``--threshold`` (``thresholds`` in ``run``
    and ``sensitivity``, ``threshold`` in ``rare``)."""
    text = text.replace("--shard K/M", "shard=(K, M)").replace("--threshold NAME=VALUE", "thresholds={NAME: VALUE}")

    def one(m: re.Match[str]) -> str:
        opt, value = m.group(1), m.group(2)
        kw = threshold if opt == "threshold" else _KEYWORDS.get(opt)
        if kw is None:
            return m.group(0)
        if value is None:
            return kw
        tail = ""
        if value.endswith(":"):
            value, tail = value[:-1], ":"
        if kw == "set":
            return f"set=[{value!r}]{tail}"
        if _NUMBER.match(value):
            return f"{kw}={value}{tail}"
        if tail:
            return f"{kw}={value!r}{tail}"
        return f"{kw} {value}"

    return _OPTION.sub(one, text)


@contextmanager
def _named(threshold: str = "thresholds") -> Iterator[None]:
    """Re-raises a RailimpactError of the library with the Python keywords for its options."""
    try:
        yield
    except RailimpactError as e:
        raise RailimpactError(_keywords(str(e), threshold)) from None


@dataclass(frozen=True)
class Param:
    """A row of ``railimpact params``.

    ``name`` is the dotted name (``striking_car.speed_kmh``), ``value`` the nominal value in
    ``unit`` (a distribution's mean), ``distribution`` the kind and parameters of the
    distribution it is drawn from (``("truncnormal", {"mean": 6.0, ...})``) or ``None``.
    """

    name: str
    value: float
    unit: str
    distribution: tuple[str, dict[str, Any]] | None


class Study:
    """A validated study.

    ``Study("studies/paper_case1.toml", set=["striking_car.speed_kmh=6"])`` reads a file;
    ``Study.from_toml(text, base_dir=...)`` parses a string (``base_dir`` resolves its curve
    file). ``threads`` is the default worker count of its evaluations (``None``: every core).
    """

    def __init__(
        self,
        path: PathLike,
        *,
        set: Sequence[str] = (),
        threads: int | None = None,
    ) -> None:
        with _named():
            self._native = _native.Study(_path("path", path), overrides=_overrides(set))
        self.threads = _threads("threads", threads)

    @classmethod
    def from_toml(
        cls,
        text: str,
        *,
        set: Sequence[str] = (),
        base_dir: PathLike = ".",
        name: str = "<string>",
        threads: int | None = None,
    ) -> Study:
        """A study from TOML text; ``name`` labels it in messages."""
        self = cls.__new__(cls)
        with _named():
            self._native = _native.Study(
                None,
                text=_text("text", text),
                overrides=_overrides(set),
                name=_text("name", name),
                base_dir=_path("base_dir", base_dir),
            )
        self.threads = _threads("threads", threads)
        return self

    @property
    def file(self) -> str:
        """The file the study came from, as given (or the name of a string)."""
        return self._native.file

    @property
    def title(self) -> str:
        return self._native.title

    def params(self) -> list[Param]:
        """Every numeric parameter: name, nominal value, unit, distribution."""
        return [Param(n, v, u, d) for (n, v, u, d) in self._native.params()]

    def random_inputs(self) -> list[Param]:
        """The parameters given as distributions, in file order (the order ``run`` samples)."""
        by_name = {p.name: p for p in self.params()}
        return [by_name[name] for (name, _, _) in self._native.random_inputs()]

    def correlations(self) -> list[tuple[int, int, float]]:
        """Spearman rank correlations ``(i, j, rho_s)`` between random inputs."""
        return self._native.sampling()[0]

    def thresholds(self) -> dict[str, list[float]]:
        """``[thresholds]``: output name -> values."""
        return dict(self._native.thresholds())

    def output_names(self) -> list[str]:
        """The per-case output columns of ``eval``, in order (``status`` follows them)."""
        return self._native.output_names()

    def _threads(self, threads: int | None) -> int | None:
        return _threads("threads", threads if threads is not None else self.threads)

    def evaluate(
        self,
        cases: Any,
        columns: Sequence[str] | None = None,
        *,
        threads: int | None = None,
    ) -> Table:
        """The ``railimpact eval`` table of ``cases``: inputs, every output, ``status``.

        ``cases`` is a 2-D float64 numpy array (one row per case) with ``columns`` naming its
        columns, a dict of 1-D arrays by parameter name, or any object with
        ``__arrow_c_stream__`` / ``__arrow_c_array__`` (pyarrow, polars, pandas >= 2.2).
        Values are in file units. The result exposes the Arrow PyCapsule interface:
        ``pyarrow.table(t)``, ``polars.DataFrame(t)``, ``pandas.DataFrame.from_arrow``-style
        readers take it without a copy.
        """
        t = self._threads(threads)
        if isinstance(cases, Mapping):
            import numpy as np

            if columns is not None:
                raise RailimpactError("columns= names the columns of a numpy array; a dict names its own")
            names = [_text("cases key", k) for k in cases]
            cols = []
            for k in names:
                col = _numbers(cases[k], "cases", k)
                if col.ndim != 1:
                    raise RailimpactError(f"cases: column `{k}` must be 1-D, not {col.ndim}-D")
                cols.append(np.ascontiguousarray(col))
            return self._native.evaluate_columns(names, cols, threads=t)
        if hasattr(cases, "__arrow_c_stream__") or hasattr(cases, "__arrow_c_array__"):
            if columns is not None:
                raise RailimpactError("columns= names the columns of a numpy array; an Arrow table names its own")
            return self._native.evaluate_arrow(cases, threads=t)
        import numpy as np

        if columns is None:
            raise RailimpactError("cases: a numpy array of cases needs columns= (one parameter name per column)")
        names = _names("columns", columns)
        x = _numbers(cases, "cases", names[0] if names else "?")
        if x.ndim != 2:
            raise RailimpactError(f"cases: must be a 2-D array (cases x parameters), not {x.ndim}-D")
        if len(names) != x.shape[1]:
            raise RailimpactError(f"columns: {len(names)} names for {x.shape[1]} columns of the array")
        cols = [np.ascontiguousarray(x[:, j]) for j in range(x.shape[1])]
        return self._native.evaluate_columns(names, cols, threads=t)

    def evaluate_array(
        self,
        x: npt.ArrayLike,
        inputs: Sequence[str],
        outputs: Sequence[str],
        *,
        threads: int | None = None,
        return_status: bool = False,
    ) -> Any:
        """Fast path: the rows of ``x`` (cases x ``inputs``, file units) to an array of
        ``outputs`` (cases x outputs). A case whose status is not ``ok`` keeps its values (as
        ``eval`` writes them); ``return_status=True`` also returns its status names."""
        import numpy as np

        names = _names("inputs", inputs)
        outs = _names("outputs", outputs)
        t = self._threads(threads)
        xa = _numbers(x, "x", names[0] if names else "?")
        if xa.ndim == 1:
            xa = xa.reshape(-1, 1)
        if xa.ndim != 2:
            raise RailimpactError(f"x: must be 2-D (cases x inputs) or 1-D (one input), not {xa.ndim}-D")
        xa = np.ascontiguousarray(xa)
        out = np.empty((xa.shape[0], len(outs)), dtype=np.float64)
        codes = np.empty(xa.shape[0], dtype=np.uint8)
        self._native.evaluate_into(xa, names, outs, out, codes, threads=t)
        if return_status:
            return out, np.asarray(status_names(), dtype=object)[codes]
        return out

    # The command line's workflows. Each writes the folder `railimpact <command>` writes and
    # returns its tables (read back from that folder).

    def run(
        self,
        *,
        samples: int,
        seed: int,
        out: PathLike,
        level: float = 0.95,
        thresholds: Mapping[str, float] | None = None,
        threads: int | None = None,
        shard: tuple[int, int] | None = None,
        target_cov: float | None = None,
    ) -> dict[str, Table]:
        """``railimpact run``: Monte Carlo; returns ``cases``, ``exceedance``, ``fragility``."""
        with _named():
            folder = _native.run(
                self._native,
                _path("out", out),
                _count("samples", samples, 1),
                seed=_seed(seed),
                level=_real("level", level),
                thresholds=_thresholds(thresholds),
                threads=self._threads(threads),
                shard=_shard(shard),
                target_cov=None if target_cov is None else _real("target_cov", target_cov),
            )
        return _tables(folder, ["cases", "exceedance", "fragility"])

    def rare(
        self,
        *,
        quantity: str,
        threshold: float,
        seed: int,
        out: PathLike,
        per_level: int = 2000,
        p0: float = 0.1,
        level: float = 0.95,
        max_levels: int = 20,
        threads: int | None = None,
        max_undecided_share: float = 0.01,
    ) -> dict[str, Any]:
        """``railimpact rare``: subset simulation of P(quantity > threshold); returns
        ``levels``, ``tail`` and ``rare`` (the facts of ``rare.json``). ``max_undecided_share``
        is ``--max-undecided-share``: the largest share of a level's samples that may be
        undecided (not settled below the level, or unstable) before the run stops."""
        import json

        with _named(threshold="threshold"):
            folder = _native.rare(
                self._native,
                _path("out", out),
                _text("quantity", quantity),
                _real("threshold", threshold),
                seed=_seed(seed),
                per_level=_count("per_level", per_level, 1),
                p0=_real("p0", p0),
                level=_real("level", level),
                max_levels=_count("max_levels", max_levels, 1),
                threads=self._threads(threads),
                max_undecided_share=_real("max_undecided_share", max_undecided_share),
            )
        result: dict[str, Any] = dict(_tables(folder, ["levels", "tail"]))
        result["rare"] = json.loads((Path(folder) / "rare.json").read_text())
        return result

    def sensitivity(
        self,
        *,
        samples: int,
        seed: int,
        out: PathLike,
        bootstrap: int = 1000,
        level: float = 0.95,
        thresholds: Mapping[str, float] | None = None,
        threads: int | None = None,
    ) -> dict[str, Table]:
        """``railimpact sensitivity``: Sobol' indices (Saltelli); returns ``sobol`` and
        ``regression``."""
        lo, hi = _native.BOOTSTRAP_RANGE
        with _named():
            folder = _native.sensitivity(
                self._native,
                _path("out", out),
                _count("samples", samples, 1),
                seed=_seed(seed),
                bootstrap=_count("bootstrap", bootstrap, lo, hi, between=True),
                level=_real("level", level),
                thresholds=_thresholds(thresholds),
                threads=self._threads(threads),
            )
        return _tables(folder, ["sobol", "regression"])

    def __repr__(self) -> str:
        return f"railimpact.Study({self.file!r})"


def _tables(folder: str, names: list[str]) -> dict[str, Table]:
    return {n: read_table(os.path.join(folder, n + ".parquet")) for n in names}
