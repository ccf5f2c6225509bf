"""A record streamed to disk: ``simulate(..., stream_to=folder)`` and :func:`load_record`."""

from __future__ import annotations

import json
import os
import pathlib
from collections.abc import Iterable, Iterator
from typing import Any

import numpy as np
import pandas as pd

from .contract import COLUMNS, SimulationResult, _columns
from .memory import _fmt_bytes, memory_limit

__all__ = ["StreamedRecord", "StreamedResult", "load_record"]


_META = "meta.json"
_FORMAT = "frictionlib record, chunks of .npy (columns × rows), version 1"
_UNITS = dict(t="s", x="m", v="m/s", z="m", F="N", u="V", u_cmd="V", x_d="m", v_d="m/s",
              a_d="m/s²", x_meas="m", v_est="m/s", z_hat="m")


class StreamedRecord:
    """A run's record on disk (``simulate(..., stream_to=folder)``), read chunk by chunk.

    The folder holds ``chunk_000000.npy``, ``chunk_000001.npy``, … — each a
    float64 array of shape (13, rows): the columns :data:`COLUMNS` in that
    order, SI units — and ``meta.json`` (the columns, their units, the rows of
    each chunk, whether the run completed and why it stopped if not, the
    settings as text). ``meta.json`` is rewritten after each chunk, so a run
    stopped by anything — Ctrl-C, a divergence, a killed kernel — leaves every
    finished chunk readable. NumPy's own format: exact floats, written at disk
    speed, read back memory-mapped; Parquet would need pyarrow and CSV is
    about a hundred times slower to write.

    Parameters
    ----------
    path : str or path
        The folder.

    Attributes
    ----------
    path : pathlib.Path
    rows : int
        Recorded samples on disk.
    complete : bool
        The run reached its end.
    stopped : str or None
        Why it did not (Ctrl-C, the SimulationError), if it did not.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = pathlib.Path(path)
        try:
            meta = json.loads((self.path / _META).read_text())
        except FileNotFoundError:
            raise ValueError(f"load_record: {self.path} holds no record ({_META} is missing; "
                             "simulate(..., stream_to=folder) writes one)") from None
        except json.JSONDecodeError as error:
            raise ValueError(f"load_record: {self.path / _META} is not readable JSON: "
                             f"{error}") from None
        if meta.get("format") != _FORMAT:
            raise ValueError(f"load_record: {self.path} holds {meta.get('format')!r}, not "
                             f"{_FORMAT!r}")
        self.meta = meta

    @property
    def rows(self) -> int:
        """Recorded samples on disk."""
        return int(self.meta["rows"])

    @property
    def complete(self) -> bool:
        """True when the run reached its end."""
        return bool(self.meta["complete"])

    @property
    def stopped(self) -> str | None:
        """Why the run did not reach its end (Ctrl-C, the SimulationError), or None."""
        return self.meta["stopped"]

    def __len__(self) -> int:
        return self.rows

    def __repr__(self) -> str:
        state = "complete" if self.complete else f"incomplete: {self.stopped}"
        return (f"StreamedRecord('{self.path}', {self.rows:,} rows in "
                f"{len(self.meta['chunks'])} chunks, {state})")

    def _arrays(self):
        for chunk in self.meta["chunks"]:
            yield np.load(self.path / chunk["file"], mmap_mode="r")

    def _index(self, name):
        if name not in COLUMNS:
            raise ValueError(f"StreamedRecord: no column {name!r}; columns: {', '.join(COLUMNS)}")
        return COLUMNS.index(name)

    def chunks(self, columns: Iterable[str] | None = None) -> Iterator[pd.DataFrame]:
        """The record as DataFrames, one per chunk (each a few MB); ``columns`` to pick some."""
        names = list(COLUMNS) if columns is None else list(columns)
        index = [self._index(c) for c in names]
        for arr in self._arrays():
            yield pd.DataFrame({c: np.array(arr[i]) for c, i in zip(names, index)})

    def column(self, name: str) -> np.ndarray:
        """One column over the whole run, as an array (8 bytes per row in memory)."""
        i = self._index(name)
        parts = [np.array(arr[i]) for arr in self._arrays()]
        return np.concatenate(parts) if parts else np.empty(0)

    def load(self, max_record_bytes: float | None = None) -> pd.DataFrame:
        """The whole record as one DataFrame, if it fits the memory limit (:func:`memory_limit`).

        Raises
        ------
        ValueError
            If it does not: then read it with :meth:`chunks` or :meth:`column`.
        """
        need = self.rows * len(COLUMNS) * 8 * 2  # the chunks and the frame built from them
        limit, source = memory_limit(max_record_bytes)
        if need > limit:
            raise ValueError(f"StreamedRecord.load: {self.rows:,} rows take about "
                             f"{_fmt_bytes(need)} to load, above the limit of "
                             f"{_fmt_bytes(limit)} ({source}): read it a chunk at a time "
                             "(.chunks()) or a column at a time (.column('x'))")
        if not self.rows:
            return pd.DataFrame({c: np.empty(0) for c in COLUMNS})
        parts = list(self._arrays())
        return pd.DataFrame({c: np.concatenate([np.asarray(a[i]) for a in parts])
                             for i, c in enumerate(COLUMNS)})


def load_record(path: str | os.PathLike[str]) -> StreamedRecord:
    """Open a record that ``simulate(..., stream_to=path)`` wrote (e.g. after a restart).

    Returns
    -------
    StreamedRecord
    """
    return StreamedRecord(path)


class StreamedResult(SimulationResult):
    """The result of ``simulate(..., stream_to=folder)``: the settings here, the record on disk.

    ``record`` is the :class:`StreamedRecord`; ``data`` loads it on first use
    (a ValueError if it would exceed the memory limit: then read
    ``record.chunks()`` or ``record.column(name)``).
    """

    def __init__(self, record: StreamedRecord, settings: dict[str, Any]) -> None:
        self.record = record
        self.settings = settings
        self._data: pd.DataFrame | None = None

    @property
    def data(self) -> pd.DataFrame:
        """The record as one DataFrame, loaded on first use (:meth:`StreamedRecord.load`)."""
        if self._data is None:
            self._data = self.record.load()
        return self._data

    def __repr__(self) -> str:
        s = self.settings
        stopped = ", interrupted" if s.get("interrupted") else ""
        return (f"StreamedResult({self.record.rows:,} samples in '{self.record.path}', "
                f"{s.get('duration')} s at {s.get('sample_rate')} Hz, "
                f"controller={s.get('controller')!r}{stopped})")


class _DiskSink:
    """Writes the chunks of a streamed run and keeps meta.json current."""

    def __init__(self, folder, model, settings):
        folder.mkdir(parents=True, exist_ok=True)
        self.folder, self.model = folder, model
        self.meta = dict(format=_FORMAT, columns=list(COLUMNS), units=_UNITS, rows=0, chunks=[],
                         complete=False,
                         stopped="running (or the process ended before the run did)",
                         settings={k: repr(v) for k, v in settings.items()})
        self._write_meta()

    def add(self, rec, times, refs):
        cols = _columns(times, rec, refs, self.model)
        rows = len(cols["t"])
        if not rows:
            return
        name = f"chunk_{len(self.meta['chunks']):06d}.npy"
        np.save(self.folder / name, np.stack([cols[c] for c in COLUMNS]))
        self.meta["chunks"].append({"file": name, "rows": rows})
        self.meta["rows"] += rows
        self._write_meta()

    def close(self, stopped=None):
        self.meta["complete"] = stopped is None
        self.meta["stopped"] = stopped
        self._write_meta()

    def _write_meta(self):
        tmp = self.folder / (_META + ".tmp")
        tmp.write_text(json.dumps(self.meta, indent=1))
        os.replace(tmp, self.folder / _META)
