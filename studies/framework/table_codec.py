"""A study table (pandas DataFrame) as netCDF 3 bytes and back, value for value.

Each column becomes one variable ``c<i>`` along the dimension ``row``, with
its name and pandas dtype in the attributes ``column_name`` (JSON) and
``pandas_dtype``:

* float and small integer columns (float16/32/64, int8/16/32) are stored in
  their own netCDF type; bool as int8;
* every other column (int64, unsigned, text, mixed objects) is stored as text,
  one JSON document per cell, ``[tag, value]`` with tag ``s`` (str), ``i``
  (int), ``f`` (float, by ``repr``), ``b`` (bool) or ``n`` (missing).

An index other than the default ``0..n-1`` is stored as leading columns
(attributes ``index_levels`` and ``index_names``). Decoding gives back the
same index, columns, dtypes and values. Anything else (dates, categories,
complex numbers, nested containers) raises :class:`UnsupportedTable`.
Decoding reads data only; nothing in the file is evaluated.
"""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pandas as pd

_NATIVE = {"float16", "float32", "float64", "int8", "int16", "int32"}


class UnsupportedTable(TypeError):
    """A table holds a column or a cell this codec cannot store exactly."""


def _cell(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)) or value is pd.NA:
        return '["n",null]'
    if isinstance(value, bool | np.bool_):
        return json.dumps(["b", bool(value)])
    if isinstance(value, int | np.integer):
        return json.dumps(["i", int(value)])
    if isinstance(value, float | np.floating):
        return json.dumps(["f", repr(float(value))])
    if isinstance(value, str):
        return json.dumps(["s", value])
    raise UnsupportedTable(f"cell of type {type(value).__name__}")


def _uncell(text: str):
    tag, value = json.loads(text)
    match tag:
        case "n":
            return None
        case "b" | "i" | "s":
            return {"b": bool, "i": int, "s": str}[tag](value)
        case "f":
            return float(value)
    raise ValueError(f"unknown cell tag {tag!r}")


def _default_index(index: pd.Index) -> bool:
    return (isinstance(index, pd.RangeIndex) and index.start == 0 and index.step == 1
            and index.name is None)


def encode_table(frame: pd.DataFrame) -> bytes:
    """The table as netCDF 3 bytes (scipy engine)."""
    import xarray as xr

    levels = 0 if _default_index(frame.index) else frame.index.nlevels
    index_names = list(frame.index.names)
    if levels:  # the index levels become the leading columns
        frame = pd.concat([frame.index.to_frame(index=False), frame.reset_index(drop=True)],
                          axis=1)
    try:
        index_names = json.dumps(index_names)
    except TypeError as exc:
        raise UnsupportedTable(f"index names {index_names!r}") from exc
    variables = {}
    for i, column in enumerate(frame.columns):
        series = frame.iloc[:, i]
        dtype = str(series.dtype)
        try:
            name = json.dumps(column)
        except TypeError as exc:
            raise UnsupportedTable(f"column name {column!r}") from exc
        if dtype in _NATIVE:
            values = series.to_numpy()
        elif dtype == "bool":
            values = series.to_numpy().astype(np.int8)
        elif dtype in ("int64", "uint8", "uint16", "uint32", "uint64", "object", "str",
                       "string"):
            values = np.array([_cell(v) for v in series.astype(object)], dtype=str)
        else:
            raise UnsupportedTable(f"column {column!r} of dtype {dtype}")
        variables[f"c{i}"] = ("row", values, {"column_name": name, "pandas_dtype": dtype})
    ds = xr.Dataset(variables, attrs={"columns": len(frame.columns), "rows": len(frame),
                                      "index_levels": levels, "index_names": index_names})
    return bytes(ds.to_netcdf(engine="scipy"))


def decode_table(data: bytes) -> pd.DataFrame:
    """The table stored by :func:`encode_table`."""
    import xarray as xr

    ds = xr.load_dataset(io.BytesIO(data), engine="scipy", mask_and_scale=False)
    columns, rows = int(ds.attrs["columns"]), int(ds.attrs["rows"])
    names, series = [], []
    for i in range(columns):
        var = ds[f"c{i}"]
        dtype = var.attrs["pandas_dtype"]
        values = var.values if rows else np.array([], dtype=var.dtype)
        if dtype in _NATIVE:
            column = pd.Series(values.astype(dtype))
        elif dtype == "bool":
            column = pd.Series(values.astype(bool))
        else:
            column = pd.Series([_uncell(str(v)) for v in values], dtype=object)
            if dtype != "object":
                column = column.astype(dtype)
        if len(column) != rows:
            raise ValueError(f"column {i} has {len(column)} rows, expected {rows}")
        names.append(json.loads(var.attrs["column_name"]))
        series.append(column)
    frame = pd.concat(series, axis=1, ignore_index=True) if series else pd.DataFrame(
        index=range(rows))
    frame.columns = names
    levels = int(ds.attrs["index_levels"])
    if levels:
        index_names = json.loads(ds.attrs["index_names"])
        index = frame.iloc[:, :levels]
        frame = frame.iloc[:, levels:]
        frame.index = (pd.Index(index.iloc[:, 0]) if levels == 1
                       else pd.MultiIndex.from_frame(index)).set_names(index_names)
    return frame
