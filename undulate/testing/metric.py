"""The metric contract (`undulate.metrics.plugins`): named scalar columns, honest when undefined.

A metric plugin is a callable ``(Trajectory) -> Mapping[str, float | int | str]``; each key ``k``
of plugin ``name`` becomes the per-trial column ``name__k``. Where the record cannot support the
quantity it raises `MissingChannelError` (via `Trajectory.require`) or `MetricUndefined`, which
the tables turn into NaN and a reason. An optional ``per_configuration(trial_rows) -> Mapping``
replaces the default mean and standard deviation per configuration, and an optional
``batch(trajectories)`` gives the call's columns of many records at once.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from undulate import registry
from undulate.metrics.base import MetricUndefined
from undulate.testing._core import Check, ContractViolation, Resolved, resolve, run_checks
from undulate.testing._core import require as _require
from undulate.testing._records import probe_records
from undulate.trajectory import CHANNELS, MissingChannelError, Trajectory

__all__ = ["check_metric", "metric_checks"]

#: A column key: a letter, then letters, digits or single underscores (a valid MATLAB name once
#: prefixed, and never the ``__`` that separates the plugin's name from its keys).
_KEY = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_UNDEFINED = (MetricUndefined, MissingChannelError)


def _resolve(metric: Any) -> Resolved:
    return resolve("metrics", metric, None, "metric")


def _name(found: Resolved, name: str | None) -> str:
    """The name the tables prefix the plugin's columns with: given, registered, or its own."""
    if name is not None:
        return name
    if found.name is not None:
        return found.name
    for entry in registry.entries("metrics"):
        loaded, _ = registry.try_load(entry)
        if loaded is found.obj:
            return entry.name
    return str(getattr(found.obj, "__name__", found.cls.__name__)).lower()


def _full_records() -> list[Trajectory]:
    return [record for record in probe_records() if record.channels == CHANNELS]


def _degraded_records() -> list[tuple[str, Trajectory]]:
    """Records a metric may not be able to measure: no channels, all NaN, one sample, gaps."""
    full = _full_records()[1]
    bare = next(record for record in probe_records() if not record.channels)
    blank = dataclasses.replace(
        full, **{name: np.full_like(getattr(full, name), np.nan) for name in CHANNELS}
    )
    gapped_arrays = {name: getattr(full, name).copy() for name in CHANNELS}
    for array in gapped_arrays.values():
        array[100:300] = np.nan  # a hardware log's dropout
    return [
        ("a record without channels", bare),
        ("a record whose channels are all NaN", blank),
        ("a one-sample record", full.truncated(1)),
        ("a record with a 2 s gap of NaN", dataclasses.replace(full, **gapped_arrays)),
    ]


def _measure(
    found: Resolved, record: Trajectory, what: str, rule: str = "metrics.undefined"
) -> Mapping[str, Any] | None:
    """The plugin's columns for one record, or None where it says the record cannot support it.

    Any other exception breaks `rule`.
    """
    try:
        produced = found.obj(record)
    except _UNDEFINED:
        return None
    except Exception as error:
        raise ContractViolation(
            rule,
            found.subject,
            f"raised {type(error).__name__}: {error} on {what}; where a record cannot support "
            f"the quantity, raise MetricUndefined or call trajectory.require(channel)",
        ) from error
    _check_columns(produced, found.subject, what)
    return produced


def _check_columns(
    produced: object, subject: str, what: str, rule: str = "metrics.columns"
) -> None:
    if not isinstance(produced, Mapping):
        raise ContractViolation(
            rule,
            subject,
            f"must return a mapping of column keys to scalars, got {type(produced).__name__} "
            f"on {what}",
        )
    for key, value in produced.items():
        _require(
            isinstance(key, str) and _KEY.fullmatch(key) and "__" not in key,
            rule,
            subject,
            f"column key {key!r} must be a letter then letters, digits and single underscores",
        )
        _require(
            isinstance(value, bool | int | float | str | np.number | np.bool_),
            rule,
            subject,
            f"column {key!r} must be a scalar (float, int or str), got {type(value).__name__}",
        )


def _check_callable(metric: Any) -> None:
    found = _resolve(metric)
    _require(
        callable(found.obj) and not isinstance(found.obj, type),
        "metrics.callable",
        found.subject,
        "a metric plugin is a function or an instance called with one Trajectory, not a class",
    )
    description = getattr(found.obj, "description", "")
    _require(
        isinstance(description, str),
        "metrics.callable",
        found.subject,
        f"description, where given, must be a str, got {type(description).__name__}",
    )


def _check_full_records(metric: Any) -> None:
    found = _resolve(metric)
    keys = []
    for index, record in enumerate(_full_records()):
        produced = _measure(
            found, record, f"probe record {index} (every channel)", "metrics.columns"
        )
        if produced is not None:
            keys.append((index, sorted(produced)))
    _require(
        keys,
        "metrics.columns",
        found.subject,
        "undefined on every probe record although each has every channel and 20 s of samples",
    )
    _require(
        all(k == keys[0][1] for _, k in keys),
        "metrics.same_columns",
        found.subject,
        "every record it measures must give the same keys, so the columns line up: "
        + "; ".join(f"record {i}: {k}" for i, k in keys),
    )


def _check_degraded_records(metric: Any) -> None:
    found = _resolve(metric)
    for what, record in _degraded_records():
        _measure(found, record, what)


def _check_determinism(metric: Any) -> None:
    found = _resolve(metric)
    record = _full_records()[1]
    before = {name: getattr(record, name).copy() for name in ("time_s", *CHANNELS)}
    first = _measure(found, record, "the ballistic probe record")
    again = _measure(found, record, "the ballistic probe record")
    _require(
        _same_values(first, again),
        "metrics.determinism",
        found.subject,
        f"the same record measured twice gave {first} and {again}",
    )
    changed = [n for n, array in before.items() if not np.array_equal(array, getattr(record, n))]
    _require(
        not changed,
        "metrics.determinism",
        found.subject,
        f"measuring a record must not change it; {', '.join(changed)} changed",
    )


def _same_values(a: Mapping[str, Any] | None, b: Mapping[str, Any] | None) -> bool:
    if a is None or b is None:
        return a is b
    if sorted(a) != sorted(b):
        return False
    for key in a:
        x, y = a[key], b[key]
        both_nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
        if not (x == y or both_nan):
            return False
    return True


def _optional_method(found: Resolved, attribute: str, rule: str, argument: str) -> Any | None:
    """The plugin's optional `attribute`, None if it has none; `rule` broken if not callable."""
    method = getattr(found.obj, attribute, None)
    if method is not None:
        _require(
            callable(method), rule, found.subject, f"{attribute} must be callable with {argument}"
        )
    return method


def _check_per_configuration(metric: Any, name: str | None = None) -> None:
    found = _resolve(metric)
    per_configuration = _optional_method(
        found, "per_configuration", "metrics.per_configuration", "the configuration's trial rows"
    )
    if per_configuration is None:
        return
    import pandas as pd

    prefix = _name(found, name)
    rows = []
    for record in _full_records():
        produced = _measure(found, record, "a probe record")
        if produced is not None:
            columns = {f"{prefix}__{key}": value for key, value in produced.items()}
            rows.append({"outcome": record.outcome.value, **columns})
    try:
        produced = per_configuration(pd.DataFrame(rows))
    except _UNDEFINED:
        return
    except Exception as error:
        raise ContractViolation(
            "metrics.per_configuration",
            found.subject,
            f"per_configuration raised {type(error).__name__}: {error} on the trial rows of "
            f"{len(rows)} probe records (columns {prefix}__<key> and outcome)",
        ) from error
    _check_columns(
        produced, found.subject, "the probe records' trial rows", "metrics.per_configuration"
    )


def _call(found: Resolved, record: Trajectory) -> Mapping[str, Any] | Exception:
    """The plugin's columns for one record, or the `MetricUndefined`/missing channel it raised."""
    try:
        return dict(found.obj(record))
    except _UNDEFINED as error:
        return error


def _check_batch(metric: Any) -> None:
    found = _resolve(metric)
    batch = _optional_method(found, "batch", "metrics.batch", "a sequence of trajectories")
    if batch is None:
        return
    full = _full_records()
    groups = [
        ("the probe records of one time base", [full[1], full[1], full[0]]),
        ("the probe records", full),
        ("records a metric may not support", [record for _, record in _degraded_records()]),
    ]
    for what, records in groups:
        try:
            results = list(batch(records))
        except Exception as error:
            raise ContractViolation(
                "metrics.batch",
                found.subject,
                f"batch raised {type(error).__name__}: {error} on {what}; return, per record, "
                "its columns, the MetricUndefined the call raises, or None",
            ) from error
        _require(
            len(results) == len(records),
            "metrics.batch",
            found.subject,
            f"batch gave {len(results)} results for {len(records)} records ({what})",
        )
        for index, (record, result) in enumerate(zip(records, results, strict=True)):
            if result is None:
                continue
            expected = _call(found, record)
            if isinstance(expected, Exception) or isinstance(result, Exception):
                same = type(result) is type(expected) and str(result) == str(expected)
            else:
                same = _same_values(dict(result), expected)
            _require(
                same,
                "metrics.batch",
                found.subject,
                f"batch gave {result!r} for record {index} of {what}, where the call gives "
                f"{expected!r}: a batch must give the call's values to the bit",
            )


def metric_checks(name: str | None = None) -> list[Check]:
    """The metric contract's checks, each run as ``check(metric)``.

    Args:
        name: the registry name the tables prefix its columns with (``name__key``), which a
            `per_configuration` reads; default: the name it is registered under, else its own
            (a function's ``__name__``, a class's name) in lower case.
    """
    return [
        Check("metrics.callable", _check_callable),
        Check("metrics.columns", _check_full_records),
        Check("metrics.undefined", _check_degraded_records),
        Check("metrics.determinism", _check_determinism),
        Check("metrics.per_configuration", _check_per_configuration, {"name": name}),
        Check("metrics.batch", _check_batch),
    ]


def check_metric(metric: Any, name: str | None = None) -> None:
    """Run every check of the metric contract; one `ContractViolation` names each broken rule.

    `metric` is the plugin object (a function or an instance) or its registry name; `name` as
    for `metric_checks`.
    """
    run_checks(metric_checks(name), metric)
