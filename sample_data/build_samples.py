"""Rebuild sample_data/ (logs, truth, scenario files, README, index.json) and docs/img/simulator_*.png.

.venv/bin/python sample_data/build_samples.py [CASE ...]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from drilldiag.simulate import simulate, to_toml, write_log
from drilldiag.simulate.samples import sample_cases

HERE = Path(__file__).resolve().parent
IMAGES = HERE.parent / "docs" / "img"


def plot(frame, truth, title: str, path: Path) -> None:
    t = frame["time_s"] / 60.0
    fig, axes = plt.subplots(4, 1, figsize=(11, 9), sharex=True)
    for name in ["p_p_bar", "p_d_bar", "p_a1_bar", "p_a2_bar", "p_a3_bar", "p_a4_bar", "p_c_bar"]:
        axes[0].plot(t, frame[name], lw=0.5, label=name.removesuffix("_bar"))
    axes[0].set_ylabel("pressure (bar)")
    axes[0].legend(ncol=7, fontsize=7, loc="upper left")
    axes[1].plot(t, frame["q_p_lpm"], lw=0.5, label="q_p")
    axes[1].plot(t, frame["q_c_lpm"], lw=0.5, label="q_c")
    axes[1].plot(t, frame["ref_q_bit_lpm"], lw=0.8, label="ref q_bit")
    axes[1].set_ylabel("flow (L/min)")
    axes[1].legend(ncol=3, fontsize=7, loc="lower left")
    axes[2].plot(t, frame["u_c_pct"], lw=0.5, label="u_c (%)")
    axes[2].plot(t, frame["ref_p_c_setpoint_bar"], lw=0.8, label="p_c set-point (bar)")
    axes[2].legend(fontsize=7, loc="lower left")
    ref = {
        "ref_q_loss_lpm": "loss (L/min)",
        "ref_q_washout_lpm": "washout (L/min)",
        "ref_q_gas_in_lpm": "gas in (L/min)",
        "ref_gas_volume_l": "gas in annulus (L)",
        "ref_packoff_dp_bar": "pack-off Δp (bar) ×100",
        "ref_bit_area_fraction": "plugged area (%)",
    }
    scale = {"ref_packoff_dp_bar": 100.0, "ref_bit_area_fraction": 100.0}
    for name, label in ref.items():
        if frame[name].abs().max() > 0:
            axes[3].plot(t, frame[name] * scale.get(name, 1.0), lw=0.9, label=label)
    axes[3].set_ylabel("truth (ref_)")
    axes[3].set_xlabel("time (min)")
    if axes[3].lines:
        axes[3].legend(fontsize=7, loc="upper left")
    for ax in axes:
        ax.axvspan(0, truth["calibration"][1] / 60.0, color="0.92", zorder=-1)
        for inc in truth["incidents"]:
            ax.axvspan(inc["start_s"] / 60.0, inc["end_s"] / 60.0, color="tab:red", alpha=0.08, zorder=-1)
        ax.grid(alpha=0.3)
    fig.suptitle(title + "  (grey: calibration, red: incidents)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main(names: list[str]) -> None:
    cases = [c for c in sample_cases() if not names or c.name in names]
    IMAGES.mkdir(parents=True, exist_ok=True)
    for case in cases:
        result = simulate(case.scenario, progress=True)
        write_log(result, HERE / case.file)
        (HERE / f"{case.name}.scenario.toml").write_text(to_toml(case.scenario), encoding="utf-8")
        plot(result.frame, result.truth, case.title, IMAGES / f"simulator_{case.name}.png")
        print(f"{case.file}: {len(result.frame)} samples")
    every = sample_cases()
    index = [{"name": c.name, "file": c.file, "title": c.title, "story": c.story} for c in every]
    (HERE / "index.json").write_text(json.dumps(index, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    lines = [
        "# Sample logs",
        "",
        "Simulated stand-ins for the paper's flow-loop cases (the rig data are not public), made by",
        "`drilldiag simulate NAME.scenario.toml -o NAME.csv` (or `.parquet`) and rebuilt with",
        "`.venv/bin/python sample_data/build_samples.py`. Each log has `NAME.truth.json`",
        "(docs/contracts.md §2) and starts with 600 s incident-free for calibration. Physics and plots:",
        "`docs/simulator.md`.",
        "",
    ]
    lines += [f"- **{c.file}** — {c.title}. {c.story}" for c in every]
    (HERE / "README.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main(sys.argv[1:])
