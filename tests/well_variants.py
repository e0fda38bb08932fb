"""Other wells for the well-fit check: edits of the bundled flow loop's file, each a physical change.

Imported by tests/pipeline/test_well_fit.py and tests/app/test_library_real_core.py; run as a script
it measures what docs/method.md's table "Does the well fit the log?" gives — 25-minute logs simulated
on each well (1300 L/min, 15 bar, a 250 L/min washout in segment 3 from 900 s), diagnosed with the
bundled file and with their own::

    .venv/bin/python tests/well_variants.py
"""

from __future__ import annotations

import json
import sys
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np

BUNDLED = resources.files("drilldiag.data").joinpath("flow_loop.toml").read_text(encoding="utf-8")
CHOKE_TABLE = (
    "[0.0, 40.0, 98.4, 116.6, 138.2, 163.8, 194.2, 272.9, 383.4, 538.7, 757.0, 1063.6, 1494.5, 2100.0]"
)
#: Each variant: the edits to the bundled file.
VARIANTS: dict[str, list[tuple[str, str]]] = {
    "loop_700m": [
        ("length_m = 1400.0              # the loop's", "length_m = 700.0  # the loop's"),
        ("[annulus]\nlength_m = 1400.0", "[annulus]\nlength_m = 700.0"),
        ("positions_m = [2.0, 350.0, 600.0, 900.0]", "positions_m = [2.0, 175.0, 300.0, 450.0]"),
    ],
    "smaller_bit": [("nozzle_area_m2 = 5.9e-4", "nozzle_area_m2 = 4.2e-4")],
    "wider_choke": [(CHOKE_TABLE, str([round(1.5 * v, 1) for v in json.loads(CHOKE_TABLE)]))],
    "narrow_drillstring": [("inner_diameter_m = 0.124", "inner_diameter_m = 0.110")],
    "moved_sensors": [
        ("positions_m = [2.0, 350.0, 600.0, 900.0]", "positions_m = [2.0, 500.0, 800.0, 1100.0]")
    ],
}


def write_well_file(folder: Path, name: str) -> Path:
    """``folder/NAME.well.toml``: the bundled file with the variant's edits ("bundled": none)."""
    text = BUNDLED
    for old, new in VARIANTS.get(name, []):
        assert old in text, old
        text = text.replace(old, new)
    text = text.replace('name = "IRIS 1400 m horizontal flow loop"', f'name = "{name}"')
    path = Path(folder) / f"{name}.well.toml"
    path.write_text(text, encoding="utf-8")
    return path


def main() -> int:
    from drilldiag.estimation.observer import theta_names
    from drilldiag.hydraulics.model import nominal_theta
    from drilldiag.logs import read_log
    from drilldiag.pipeline.diagnoser import Diagnoser
    from drilldiag.simulate import Incident, Scenario, simulate, write_log
    from drilldiag.well import load_well

    scenario = Scenario(
        duration_s=1500.0,
        pump_lpm=((0.0, 1300.0),),
        choke_setpoint_bar=((0.0, 15.0),),
        incidents=(
            Incident("washout", start_s=900.0, end_s=1400.0, magnitude=250.0, position=3, ramp_s=120.0),
        ),
        seed=7,
    )
    folder = Path(tempfile.mkdtemp(prefix="well_variants_"))
    bundled = write_well_file(folder, "bundled")
    for name in ("bundled", *VARIANTS):
        own = write_well_file(folder, name)
        log_path = write_log(simulate(scenario, well=load_well(own)), folder / f"{name}.csv")
        for well_path in (bundled, own) if name != "bundled" else (bundled,):
            well = load_well(well_path)
            log = read_log(log_path, well=well)
            diagnoser = Diagnoser(well)
            d = diagnoser.run(log, diagnoser.calibrate(log, (0.0, 600.0)))
            h0 = d.monitoring & (d.time_s <= 600.0)
            ratios = {
                n: round(float(np.median(d.estimates[n].to_numpy()[h0]) / v), 3)
                for n, v in zip(theta_names(well.n_annulus), nominal_theta(well).vector(), strict=True)
            }
            print(json.dumps({"log": name, "well": well.name, "theta/file": ratios, "warnings": d.warnings}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
