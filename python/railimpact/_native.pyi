"""Stubs of the native module (``python/src/lib.rs``); the public API is ``railimpact``."""

import os
from typing import Any, final

__all__ = [
    "RailimpactError",
    "Study",
    "Table",
    "status_names",
    "read_table",
    "run",
    "rare",
    "sensitivity",
    "__version__",
    "MAX_THREADS",
    "BOOTSTRAP_RANGE",
]

__version__: str
MAX_THREADS: int
BOOTSTRAP_RANGE: tuple[int, int]

class RailimpactError(ValueError):
    """Bad input: the command line's one-line message, naming the file, key and value."""

@final
class Table:
    """Result columns (Float64, UInt64 ``steps``, Utf8 ``status``) behind the Arrow PyCapsule
    interface: ``pyarrow.table(t)``, ``polars.DataFrame(t)`` read it without a copy."""

    @property
    def column_names(self) -> list[str]: ...
    @property
    def num_rows(self) -> int: ...
    def __len__(self) -> int: ...
    def __arrow_c_schema__(self) -> object: ...
    def __arrow_c_stream__(self, requested_schema: object | None = None) -> object: ...

@final
class Study:
    def __new__(
        cls,
        path: str | os.PathLike[str] | None = None,
        *,
        text: str | None = None,
        overrides: list[str] = ...,
        name: str | None = None,
        base_dir: str | os.PathLike[str] | None = None,
    ) -> Study: ...
    @property
    def file(self) -> str: ...
    @property
    def title(self) -> str: ...
    @property
    def path(self) -> str | None: ...
    @property
    def overrides(self) -> list[str]: ...
    def params(self) -> list[tuple[str, float, str, tuple[str, dict[str, Any]] | None]]: ...
    def random_inputs(self) -> list[tuple[str, tuple[str, dict[str, Any]], str]]: ...
    def sampling(self) -> tuple[list[tuple[int, int, float]], bool]: ...
    def thresholds(self) -> list[tuple[str, list[float]]]: ...
    def output_names(self) -> list[str]: ...
    def evaluate_columns(
        self, names: list[str], columns: list[Any], threads: int | None = None, label: str = ...
    ) -> Table: ...
    def evaluate_arrow(self, data: Any, threads: int | None = None, label: str = ...) -> Table: ...
    def evaluate_into(
        self,
        x: Any,
        inputs: list[str],
        outputs: list[str],
        out: Any,
        status: Any,
        threads: int | None = None,
    ) -> int: ...

def status_names() -> list[str]: ...
def read_table(path: str | os.PathLike[str]) -> Table: ...
def run(
    study: Study,
    out: str | os.PathLike[str],
    samples: int,
    seed: int = 1,
    level: float = 0.95,
    thresholds: list[tuple[str, float]] = ...,
    threads: int | None = None,
    shard: tuple[int, int] | None = None,
    target_cov: float | None = None,
) -> str: ...
def rare(
    study: Study,
    out: str | os.PathLike[str],
    quantity: str,
    threshold: float,
    seed: int = 1,
    per_level: int = 2000,
    p0: float = 0.1,
    level: float = 0.95,
    max_levels: int = 20,
    threads: int | None = None,
    max_undecided_share: float = 0.01,
) -> str: ...
def sensitivity(
    study: Study,
    out: str | os.PathLike[str],
    samples: int,
    seed: int = 1,
    bootstrap: int = 1000,
    level: float = 0.95,
    thresholds: list[tuple[str, float]] = ...,
    threads: int | None = None,
) -> str: ...
