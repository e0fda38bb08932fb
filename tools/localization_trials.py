"""Localization accuracy (issue 14, part 3): losses, washouts and pack-offs in every segment of four
wells, simulated in steady operation and diagnosed with the default settings.

Per (well, seed) four logs, one per size rank; each log: 600 s incident-free calibration, then one
incident of every type in every segment, in a seeded random order, each 240 s long (30 s ramps; other
lengths with ``--active-s`` and ``--ramp-s``) and 60 s apart, at a seeded random point of the middle
80 % of its segment. The simulator puts it on the nearest grid node inside the segment:
``--spacing-m`` (default 20 m) sets the grid, so the incident lies within 10 m of that point (the
simulator's default 100 m grid would pile every incident of a 250-300 m segment onto its two nodes).
Pump flow and choke set-point change with the seed (steady within a log). Wells: the bundled 1400 m
loop, a 700 m loop (sensors at 2/175/300/450 m), a 1000 m loop (2/250/430/640 m, a smaller bit) and
the bundled loop with its sensors moved up (2/500/800/1100 m, ``tests/well_variants.py``'s
``moved_sensors``).

An incident's outcome is read from the first event that starts within it: ``right`` / ``wrong`` /
``unlocated`` position when the type is right, else ``mistyped``, or ``missed`` without an event.

    .venv/bin/python tools/localization_trials.py                   # seeds 1 2, all wells
    .venv/bin/python tools/localization_trials.py --seeds 3 --wells loop_700m --logs /tmp/loc
    .venv/bin/python tools/localization_trials.py --sizes 1 2        # only size ranks 1 and 2 (0-based)
    .venv/bin/python tools/localization_trials.py --active-s 60 --ramp-s 10   # short incidents
    .venv/bin/python tools/localization_trials.py --default-grid    # the simulator's 14 cells

``--logs DIR`` keeps the simulated logs there and reuses them on the next run (the diagnosis is always
run afresh). One JSON line per incident (``placed_m``: where the simulator put it), then the tables
(``--quiet``: tables only). The tool runs OpenBLAS on one thread: the simulator's dense solve of a 20 m
grid (142 unknowns) was 12-19 times slower on two threads of a shared 2-core machine.
"""

from __future__ import annotations

import os

# Before numpy loads OpenBLAS (see the module docstring).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import io
import json
import re
import sys
import tempfile
from collections import Counter
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from drilldiag import Diagnoser, read_log
from drilldiag.simulate import Incident, Scenario, simulate
from drilldiag.simulate.grid import build_grid
from drilldiag.simulate.incidents import place
from drilldiag.simulate.scenario import PlantSettings
from drilldiag.well import WellConfig, load_well

TYPES = ("lost_circulation", "washout", "pack_off")
#: Sizes per type (L/min, L/min, bar), by rank: rank r of every type goes into the same log.
SIZES = {
    "lost_circulation": (50.0, 100.0, 250.0, 400.0),
    "washout": (40.0, 80.0, 120.0, 200.0),
    "pack_off": (0.1, 0.2, 0.3, 0.5),
}
#: The issue's goal: these sizes and up placed in the right segment (>= 90 %), in a wrong one < 3 %.
GOAL_FROM = {"lost_circulation": 100.0, "washout": 80.0, "pack_off": 0.2}
#: (name, annulus length m, sensor distances from the bit m, bit nozzle area m²).
WELLS = {
    "bundled": (1400.0, (2.0, 350.0, 600.0, 900.0), 5.9e-4),
    "loop_700m": (700.0, (2.0, 175.0, 300.0, 450.0), 5.9e-4),
    "loop_1000m": (1000.0, (2.0, 250.0, 430.0, 640.0), 5.0e-4),
    "moved_sensors": (1400.0, (2.0, 500.0, 800.0, 1100.0), 5.9e-4),
}
#: Operating point (pump L/min, choke set-point bar) by seed, cycled.
OPERATION = ((1300.0, 15.0), (900.0, 25.0), (1500.0, 10.0), (600.0, 20.0))
CALIBRATION_S = 600.0
ACTIVE_S, RAMP_S, GAP_S = 240.0, 30.0, 60.0
#: Default simulator grid spacing of the trials, m: incidents within 10 m of their drawn point.
SPACING_M = 20.0


def make_well(name: str) -> WellConfig:
    """The bundled flow loop with another length, sensor positions (flat) and bit."""
    length, positions, nozzle = WELLS[name]
    text = resources.files("drilldiag.data").joinpath("flow_loop.toml").read_text(encoding="utf-8")
    text = re.sub(r"length_m = 1400\.0", f"length_m = {length}", text)
    text = re.sub(r"positions_m = \[[^\]]*\]", f"positions_m = {list(positions)}", text)
    text = re.sub(r"heights_m = \[[^\]]*\]", f"heights_m = {[-3.0] * len(positions)}", text)
    text = re.sub(r"nozzle_area_m2 = [0-9.e-]+", f"nozzle_area_m2 = {nozzle}", text)
    text = text.replace('name = "IRIS 1400 m horizontal flow loop"', f'name = "{name}"')
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"{name}.well.toml"
        path.write_text(text, encoding="utf-8")
        return load_well(path)


@dataclass(frozen=True)
class Planned:
    type: str
    position: int
    magnitude: float
    start_s: float
    end_s: float
    distance_m: float
    ramp_s: float = RAMP_S


def plan(
    well: WellConfig, seed: int, rank: int, active_s: float = ACTIVE_S, ramp_s: float = RAMP_S
) -> tuple[Planned, ...]:
    """One incident of each type in each segment, in a random order, at random points mid-segment."""
    rng = np.random.default_rng([seed, rank, len(well.segment_bounds_m)])
    cases = [(t, p + 1) for t in TYPES for p in range(well.n_annulus)]
    order = rng.permutation(len(cases))
    out = []
    for slot, i in enumerate(order):
        kind, position = cases[i]
        lo, hi = well.segment_bounds_m[position - 1]
        start = CALIBRATION_S + 60.0 + slot * (active_s + GAP_S)
        distance = float(lo + (hi - lo) * rng.uniform(0.1, 0.9))
        out.append(Planned(kind, position, SIZES[kind][rank], start, start + active_s, distance, ramp_s))
    return tuple(out)


def plant_settings(well: WellConfig, spacing_m: float | None) -> PlantSettings:
    """The simulator's settings with ``cells`` giving about ``spacing_m`` between grid nodes (None: the
    simulator's default, 14 cells)."""
    if spacing_m is None:
        return PlantSettings()
    return PlantSettings(cells=max(4, round(well.annulus.length_m / spacing_m)))


def placed_distances(well: WellConfig, plant: PlantSettings, scenario: Scenario) -> list[float]:
    """Where the simulator puts each incident (its grid node or face), m from the bit."""
    grid = build_grid(well, plant.cells, plant.bit_inertia_length_m)
    return [place(inc, well, grid, i).distance_m for i, inc in enumerate(scenario.incidents)]


def simulated_log(
    well_name: str,
    well: WellConfig,
    seed: int,
    rank: int,
    incidents,
    logs: Path | None,
    spacing_m: float | None,
):
    q, p_c = OPERATION[(seed - 1) % len(OPERATION)]
    plant = plant_settings(well, spacing_m)
    scenario = Scenario(
        duration_s=incidents[-1].end_s + GAP_S,
        pump_lpm=((0.0, q),),
        choke_setpoint_bar=((0.0, p_c),),
        incidents=tuple(
            Incident(i.type, i.start_s, i.end_s, i.magnitude, i.position, i.ramp_s, i.distance_m)
            for i in incidents
        ),
        plant=plant,
        seed=seed * 100 + rank,
    )
    length = f"_{incidents[0].end_s - incidents[0].start_s:g}s{incidents[0].ramp_s:g}" if incidents else ""
    name = f"{well_name}_seed{seed}_rank{rank}{length}_cells{plant.cells}.parquet"
    path = logs / name if logs else None
    if path is not None and path.exists():
        data = path.read_bytes()
    else:
        buffer = io.BytesIO()
        simulate(scenario, well).frame.to_parquet(buffer, index=False)
        data = buffer.getvalue()
        if path is not None:
            path.write_bytes(data)
    return read_log(data, well=well, name=name), q, placed_distances(well, plant, scenario)


def outcome(incident: Planned, events) -> tuple[str, dict]:
    hit = next((e for e in events if incident.start_s - 5.0 <= e.start_s <= incident.end_s), None)
    if hit is None:
        return "missed", {}
    info = {
        "event_type": hit.type,
        "event_position": hit.position,
        "delay_s": round(hit.start_s - incident.start_s, 1),
    }
    info["margin_nats"] = getattr(hit, "position_margin_nats", None)
    if hit.type != incident.type:
        return "mistyped", info
    if hit.position is None:
        return "unlocated", info
    return ("right" if hit.position == incident.position else "wrong"), info


def run(
    wells,
    seeds,
    ranks,
    logs: Path | None,
    quiet: bool,
    active_s: float = ACTIVE_S,
    ramp_s: float = RAMP_S,
    spacing_m: float | None = SPACING_M,
) -> list[dict]:
    rows = []
    for well_name in wells:
        well = make_well(well_name)
        for seed in seeds:
            for rank in ranks:
                incidents = plan(well, seed, rank, active_s, ramp_s)
                log, q, placed = simulated_log(well_name, well, seed, rank, incidents, logs, spacing_m)
                diagnoser = Diagnoser(well)
                d = diagnoser.run(log, diagnoser.calibrate(log, (0.0, CALIBRATION_S)))
                for inc, placed_m in zip(incidents, placed, strict=True):
                    result, info = outcome(inc, d.events)
                    row = {"well": well_name, "seed": seed, "pump_lpm": q, "type": inc.type}
                    row |= {
                        "size": inc.magnitude,
                        "segment": inc.position,
                        "distance_m": round(inc.distance_m),
                        "placed_m": round(placed_m),
                    }
                    row |= {"outcome": result, **info}
                    rows.append(row)
                    if not quiet:
                        print(json.dumps(row), flush=True)
    return rows


def tables(rows: list[dict]) -> str:
    """Counts of right / wrong / unlocated / mistyped / missed per type and size, and per type and
    segment; then the goal line per type."""
    frame = pd.DataFrame(rows)
    columns = ["right", "wrong", "unlocated", "mistyped", "missed"]
    out = []
    for by in ("size", "segment", "well"):
        counts = frame.groupby(["type", by])["outcome"].value_counts().unstack(fill_value=0)
        out.append(counts.reindex(columns=columns, fill_value=0).to_string())
    goal = frame[[s >= GOAL_FROM[t] for t, s in zip(frame["type"], frame["size"], strict=True)]]
    for kind, part in goal.groupby("type"):
        c = Counter(part["outcome"])
        n = len(part)
        out.append(
            f"goal sizes, {kind} (>= {GOAL_FROM[kind]:g}): right {c['right']}/{n} = {c['right'] / n:.0%}, "
            f"wrong {c['wrong']}/{n} = {c['wrong'] / n:.0%}, unlocated {c['unlocated']}, "
            f"mistyped {c['mistyped']}, missed {c['missed']}"
        )
    c, n = Counter(goal["outcome"]), len(goal)
    out.append(f"goal sizes, all: right {c['right'] / n:.1%}, wrong {c['wrong'] / n:.1%} of {n}")
    return "\n\n".join(out)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--wells", nargs="+", default=list(WELLS), choices=list(WELLS))
    parser.add_argument("--sizes", type=int, nargs="+", default=[0, 1, 2, 3], help="size ranks 0-3")
    parser.add_argument("--logs", type=Path, default=None, help="keep and reuse simulated logs here")
    parser.add_argument("--active-s", type=float, default=ACTIVE_S, help="incident length, ramps included")
    parser.add_argument("--ramp-s", type=float, default=RAMP_S, help="incident ramp up (and down) length")
    parser.add_argument("--spacing-m", type=float, default=SPACING_M, help="simulator grid spacing, m")
    parser.add_argument(
        "--default-grid", action="store_true", help="the simulator's default 14 cells (before localize6)"
    )
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    if args.logs:
        args.logs.mkdir(parents=True, exist_ok=True)
    rows = run(
        args.wells,
        args.seeds,
        args.sizes,
        args.logs,
        args.quiet,
        args.active_s,
        args.ramp_s,
        None if args.default_grid else args.spacing_m,
    )
    print(tables(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
