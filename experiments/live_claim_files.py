"""A finished live experiment kept as a folder (or its zip): per-seed CSV, summary JSON with
its settings and verdict, the figure as PNG, a markdown section in the report's format; and
read back, so the Experiments tab can show it again.
"""

from __future__ import annotations

import csv
import io
import json
import math
import zipfile
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ..core.files import save_figure, write_atomically
from .lazy_pyplot import plt
from .live_claim import (
    LiveRun,
    LiveSettings,
    SeedPoint,
    Verdict,
    claim_named,
    command,
    live_experiment,
)
from .statistics import Comparison

SEEDS_CSV, SUMMARY_JSON, SETTINGS_JSON = "seeds.csv", "summary.json", "settings.json"
FIGURE_PNG, SECTION_MD = "figure.png", "section.md"
FORMAT = 1  # summary.json's layout; a newer one is refused with one line


def _number(value: float) -> float | None:
    return None if math.isnan(value) else value


def summary(run: LiveRun) -> dict[str, Any]:
    """What summary.json holds: claim, settings, each seed's measures, lines, verdict."""
    verdict = None
    if run.verdict is not None:
        verdict = asdict(run.verdict)
    return {
        "format": FORMAT,
        "claim": run.claim.key,
        "settings": run.settings.model_dump(),
        "state": run.state,
        "command": command(run.claim, run.settings),
        "seeds": [
            {
                "seed": p.seed,
                "error": p.error,
                "wall_s": round(p.wall_s, 2),
                "measures": {k: [_number(a), _number(b)] for k, (a, b) in p.measures.items()},
            }
            for p in run.points
        ],
        "lines": list(run.lines),
        "verdict": verdict,
    }


def seeds_csv(run: LiveRun) -> str:
    """One row per run (seed, experiment, learner or twin): the claim's measure and the
    summary numbers every run has."""
    out = io.StringIO()
    writer = csv.writer(out)
    keys = ("mean_speed", "straightness", "emergence_time_s", "path_length")
    writer.writerow(("seed", "experiment", run.claim.metric, *keys))
    for key, runs in sorted(run.results.items()):
        for case in runs:
            row = [case.summary.get(name) for name in (run.claim.metric, *keys)]
            writer.writerow((case.seed, key, *("" if v is None else v for v in row)))
    return out.getvalue()


def draw(run: LiveRun, path: Path) -> None:
    """The tab's chart as a PNG: each seed's learner and twin, the thresholds, LpzRobots'."""
    figure, axis = plt.subplots(figsize=(6.4, 3.6))
    markers = ("o", "s")
    for k, key in enumerate(run.claim.experiments):
        done = [p for p in run.points if p.error is None]
        seeds = [p.seed for p in done]
        for role, name in enumerate(("learner", "frozen twin")):
            axis.scatter(
                [s + (0.1 if role else -0.1) for s in seeds],
                [p.measures[key][role] for p in done],
                marker=markers[k % 2],
                facecolors="none" if role else f"C{k}",
                edgecolors=f"C{k}",
                label=f"{key}, {name}",
            )
    for name, value in run.claim.thresholds:
        axis.axhline(value, color="0.4", dashes=(4, 3), linewidth=1)
        axis.annotate(name, (0, value), xycoords=("axes fraction", "data"), fontsize=8)
    if run.claim.lpz is not None:
        what, low, high = run.claim.lpz
        axis.axhspan(low, high, color="orange", alpha=0.25, label=what)
    axis.set_xlabel("seed")
    axis.set_ylabel(run.claim.metric_label)
    title = run.claim.label
    if run.verdict is not None:
        title += f": {run.verdict.verdict}"
    axis.set_title(title, fontsize=10)
    axis.legend(fontsize=7, loc="best")
    save_figure(figure, path, dpi=110)
    plt.close(figure)


def section(run: LiveRun) -> str:
    """The experiment as a section of report.md, in its verdict format."""
    experiment = live_experiment(run.claim, run.claim.experiments[0], run.settings)
    settings = json.dumps(experiment.settings) if experiment.settings else "defaults"
    done = sum(p.error is None for p in run.points)
    minutes = run.settings.seconds / 60
    verdict = run.verdict
    line = command(run.claim, run.settings)
    lines = [
        f"### {run.claim.label} ({minutes:.3g} min per seed)",
        "",
        f"- Paper: {run.claim.sentence}",
        f"- Settings: {experiment.scene}, {experiment.sensors} sensors, {settings}; {done} "
        f"seeds, each beside its frozen twin (the Experiments tab; `{line}`).",
        f"- Measured: {verdict.numbers if verdict else 'no seed finished'}.",
    ]
    if verdict is not None:
        lines.append(f"- {verdict.compared_what}: {verdict.compared.words()}.")
        lines.append(f"- Verdict: **{verdict.verdict}**.")
    lines += [*(f"- {line}" for line in run.lines if "failed" in line), ""]
    lines += [f"![{run.claim.label}]({FIGURE_PNG})", ""]
    return "\n".join(lines)


def write_folder(run: LiveRun, out: Path) -> Path:
    """Write the finished experiment into ``out``; returns it."""
    out.mkdir(parents=True, exist_ok=True)
    write_atomically(out / SEEDS_CSV, seeds_csv(run))
    write_atomically(out / SUMMARY_JSON, json.dumps(summary(run), indent=1) + "\n")
    write_atomically(out / SETTINGS_JSON, run.settings.model_dump_json(indent=1) + "\n")
    write_atomically(out / SECTION_MD, section(run))
    draw(run, out / FIGURE_PNG)
    return out


def folder_zip(run: LiveRun, name: str) -> bytes:
    """The folder ``write_folder`` writes, as one zip (the tab's download) under ``name``/."""
    import tempfile

    buffer = io.BytesIO()
    with tempfile.TemporaryDirectory() as scratch:
        folder = write_folder(run, Path(scratch) / name)
        with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
            for path in sorted(folder.iterdir()):
                archive.write(path, f"{name}/{path.name}")
    return buffer.getvalue()


class KeptError(ValueError):
    """A file that is no kept experiment; its message is one line for the user."""


def read_summary(data: bytes) -> dict[str, Any]:
    """summary.json out of a zip the tab made, or the JSON itself."""
    if data[:2] == b"PK":
        try:
            with zipfile.ZipFile(io.BytesIO(data)) as archive:
                names = [n for n in archive.namelist() if n.endswith("/" + SUMMARY_JSON)]
                names += [n for n in archive.namelist() if n == SUMMARY_JSON]
                if not names:
                    raise KeptError(f"the zip holds no {SUMMARY_JSON}")
                data = archive.read(names[0])
        except zipfile.BadZipFile as error:
            raise KeptError(f"not a readable zip ({error})") from None
    try:
        found = json.loads(data)
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise KeptError(f"not a kept experiment ({error})") from None
    if not isinstance(found, dict) or found.get("format") != FORMAT:
        raise KeptError(f"not a kept experiment of format {FORMAT}")
    return found


def loaded_run(data: bytes) -> LiveRun:
    """A kept experiment as a finished LiveRun the tab shows (its runs' rows are not kept,
    so its seeds can be opened again from their settings, not from the rows)."""
    found = read_summary(data)
    try:
        claim = claim_named(found["claim"])
        settings = LiveSettings.model_validate(found["settings"])
        run = LiveRun(claim, settings)
        run.state = "loaded"
        run.points = [
            SeedPoint(
                int(p["seed"]),
                {k: _pair(v) for k, v in p["measures"].items()},
                p.get("error"),
                float(p.get("wall_s", 0.0)),
            )
            for p in found["seeds"]
        ]
        run.lines = [str(line) for line in found.get("lines", [])]
        if found.get("verdict"):
            v = dict(found["verdict"])
            c = dict(v.pop("compared"))
            c["delta_ci"], c["median_difference_ci"] = (
                tuple(_nan(x) for x in c["delta_ci"]),
                tuple(_nan(x) for x in c["median_difference_ci"]),
            )
            compared = Comparison(**{k: _nan(x) if k not in ("delta_ci", "median_difference_ci")
                                     else x for k, x in c.items()})  # fmt: skip
            run.verdict = Verdict(compared=compared, **v)
    except (KeyError, TypeError, ValueError) as error:
        raise KeptError(f"a kept experiment with a missing or bad part ({error})") from None
    run.version += 1
    return run


def _nan(value: Any) -> Any:
    return math.nan if value is None else value


def _pair(values: list[float | None]) -> tuple[float, float]:
    learner, twin = values
    return float(_nan(learner)), float(_nan(twin))
