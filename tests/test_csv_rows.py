"""The loop's CSV formatter writes what Python's own "%.12g" writes."""

import numpy as np

from letitroll.core.loop.native import format_rows
from letitroll.experiments.headless_run import CSV_DIGITS


def test_c_formatted_rows_are_pythons_text_to_the_character():
    rng = np.random.default_rng(3)
    scales = 10.0 ** rng.integers(-15, 15, (500, 6))
    table = np.column_stack(
        [rng.standard_normal((500, 6)) * scales, np.zeros(500), np.full(500, -1e-320)]
    )
    table[::7, 0], table[::11, 1], table[::13, 2] = np.nan, np.inf, -np.inf
    table[::17, 3] = -np.nan  # a NaN with its sign set: Python writes no sign
    row = ",".join([f"%.{CSV_DIGITS}g"] * table.shape[1]) + "\n"
    expected = "".join(row % tuple(values) for values in table.tolist())
    assert format_rows(table, CSV_DIGITS) == expected


def test_no_rows_is_no_text():
    assert format_rows(np.zeros((0, 4)), CSV_DIGITS) == ""
