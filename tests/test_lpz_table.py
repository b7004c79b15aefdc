"""LpzRobots' numbers are one table whose stored file is what ``reproduce --peer`` writes:
every entry stored with its command and date, in its analysis's shape; every LpzRobots
number README.md, DESIGN.md and docs/ cite is one of them; the report's prose reads them."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from letitroll.experiments import lpz_measured
from letitroll.experiments.live_claim import LIVE_CLAIMS
from letitroll.experiments.paper import EXPERIMENTS

ROOT = Path(lpz_measured.__file__).resolve().parents[1]


@pytest.fixture
def stored_afterwards():
    yield
    lpz_measured.use(lpz_measured.STORED)


def test_every_entry_is_stored_with_its_command_date_and_shape():
    stored = json.loads(lpz_measured.STORED_FILE.read_text())["entries"]
    assert set(stored) == set(lpz_measured.ENTRIES)
    for entry in lpz_measured.TABLE:
        kept = stored[entry.name]
        assert kept["command"] == entry.command(), entry.name
        assert re.fullmatch(r"\d{4}-\d{2}-\d{2}", kept["date"])
        numbers = lpz_measured.STORED.values[entry.name]
        if entry.analysis == "window_speeds":
            assert sorted(numbers) == list(entry.seeds)
            # 2 min logged every 0.1 s to 119.9 s: 23 whole 5 s windows
            assert {len(v) for v in numbers.values()} == {entry.minutes * 12 - 1}
        else:
            assert tuple(numbers) == entry.keys, entry.name
            for value in numbers.values():
                if entry.analysis == "seeds":
                    assert isinstance(value, tuple) and len(value) == len(entry.seeds)
                else:
                    assert isinstance(value, float | int)


def test_the_stored_file_reads_back_as_written(tmp_path):
    """to_json and from_json are inverse: the form ``--peer`` writes is the form read."""
    again = lpz_measured.from_json(lpz_measured.to_json(lpz_measured.STORED, "2000-01-01"))
    assert again.values == lpz_measured.STORED.values
    assert again.dates == lpz_measured.STORED.dates


def test_fill_puts_the_active_numbers_into_prose(stored_afterwards):
    name = "fig4_study/set_a/ir"
    values = (0.5, 0.7)
    marked = {name: {"straightness": values, "mean_speed": values, "moving_share": values}}
    lpz_measured.use(lpz_measured.PeerNumbers(marked, "measured for the test"))
    text = lpz_measured.fill(
        "IR {lpz:fig4_study/set_a/ir:straightness} ({lpz:" + name + ":mean_speed:.3f})"
    )
    assert text == "IR 0.60 (0.600)"
    with pytest.raises(KeyError):
        lpz_measured.fill("{lpz:no/such/entry:straightness}")


def test_every_token_in_the_papers_prose_names_an_entry_and_key():
    tokens = [t for e in EXPERIMENTS for t in lpz_measured.TOKEN.findall(e.tried)]
    assert tokens  # the Fig. 2 and Fig. 4 prose cite LpzRobots
    for name, key, _ in tokens:
        assert key in lpz_measured.ENTRIES[name].keys
    for experiment in EXPERIMENTS:
        assert "{lpz:" not in lpz_measured.fill(experiment.tried)


def test_the_labs_lpzrobots_bands_are_the_tables(stored_afterwards):
    shown = {c.key: c.lpz for c in LIVE_CLAIMS if c.lpz is not None}
    assert set(shown) == set(lpz_measured.CLAIM_BANDS)
    for key, band in shown.items():
        assert band == lpz_measured.band(key)
        assert lpz_measured.claim_entries(key)
    assert lpz_measured.claim_entries("hills_axis") == ()
    assert lpz_measured.plane_speeds() == lpz_measured.band("learning")[1:]


def _text(path: str) -> str:
    """A file's text with its line breaks and runs of spaces as single spaces."""
    return " ".join((ROOT / path).read_text().split())


# Every LpzRobots number that README.md, DESIGN.md and docs/science.md cite (the report's are
# printed from the table): (file, the words around it, "{}" for the number, entry, key, its
# format; a per-seed entry's number is its mean). The open-loop grid (docs/lpzrobots.md) is
# tools/lpzrobots/open_loop.py's, and docs/lpzrobots.md is the physics notes' own.
CITED = (
    ("README.md", "as LpzRobots' own sphere does ({} d/s from 30 s on", "frozen/cinit-0.01",
     "speed_after_30s", ".2f"),
    ("docs/science.md", "LpzRobots' sphere does the same: {} d/s from 30 s on",
     "frozen/cinit-0.01", "speed_after_30s", ".2f"),
    ("docs/science.md", "theirs {})", "family/corridor/axis/dep", "longest_lap_run", ".0f"),
    ("DESIGN.md", "on the plane (theirs {})", "family/plane/axis/dep", "mean_speed", ".2f"),
    ("DESIGN.md", "(theirs {} in 20 min,", "family/corridor/axis/dep", "longest_lap_run", ".2f"),
    ("DESIGN.md", "in 20 min, at {} d/s)", "family/corridor/axis/dep", "mean_speed", ".2f"),
    ("DESIGN.md", "(theirs {} in 20;", "family/corridor/axis/sox", "longest_lap_run", ".2f"),
    ("DESIGN.md", "4.12 d/s on the plane (theirs {})", "family/plane/axis/dep", "mean_speed",
     ".2f"),
    ("DESIGN.md", "in the corridor (theirs {});", "family/corridor/axis/dep", "longest_lap_run",
     ".2f"),
    ("DESIGN.md", "Sox axis 1.20 d/s (theirs {})", "family/plane/axis/sox", "mean_speed", ".2f"),
    ("DESIGN.md", "IR 1.82 (theirs {})", "family/plane/ir/sox", "mean_speed", ".2f"),
    ("DESIGN.md", "Sox IR corridor 1.95 laps (theirs {})", "family/corridor/ir/sox",
     "longest_lap_run", ".2f"),
    ("DESIGN.md", "6.2 axis laps (theirs {} /", "family/corridor/ir/invertmotornstep",
     "longest_lap_run", ".2f"),
    ("DESIGN.md", "/ {}). Two cells", "family/corridor/axis/invertmotornstep", "longest_lap_run",
     ".2f"),
    ("DESIGN.md", "15.7 laps in a row (theirs {})", "family/corridor/ir/dep", "longest_lap_run",
     ".2f"),
    ("DESIGN.md", "sensors 10.8 (theirs {})", "family/corridor/axis/sox", "longest_lap_run",
     ".2f"),
    ("DESIGN.md", "5 s windows up to {} d/s", "emergence", "(fastest window)", ".1f"),
    ("DESIGN.md", "the `frozen/*` entries, {} d/s from 30 s", "frozen/cinit-0.01",
     "speed_after_30s", ".2f"),
)  # fmt: skip


@pytest.mark.parametrize(("path", "words", "name", "key", "form"), CITED)
def test_each_cited_lpzrobots_number_is_the_stored_entrys(path, words, name, key, form):
    value = lpz_measured.STORED.values[name].get(key)
    if name == "emergence":  # its one cited number: the fastest window of any seed
        value = max(max(windows) for windows in lpz_measured.STORED.values[name].values())
    value = float(np.mean(value)) if isinstance(value, tuple) else float(value)
    cited = words.format(format(value, form))
    assert cited in _text(path), f"{path} should say '{cited}' ({name} {key} is {value})"
