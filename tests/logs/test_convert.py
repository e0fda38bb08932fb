"""``drilldiag convert``: the canonical table of whatever channels a file has, with the reader's notices,
none of the diagnosis requirements."""

from __future__ import annotations

import numpy as np
import pandas as pd
from witsml_documents import rig_names, si_units, witsml_document

from drilldiag import cli


def test_a_partial_csv_converts_with_what_it_has(tmp_log, log_frame, tmp_path, capsys):
    frame = log_frame(30)[["time_s", "p_p_bar", "q_p_lpm", "p_a2_bar"]].assign(rpm=80.0)
    out = tmp_path / "out.csv"
    assert cli.main(["convert", str(tmp_log(frame)), "-o", str(out)]) == 0
    written = pd.read_csv(out)
    # Canonical columns in their documented order, unknown ones after them, values untouched.
    assert list(written.columns) == ["time_s", "q_p_lpm", "p_p_bar", "p_a2_bar", "rpm"]
    np.testing.assert_allclose(written["p_p_bar"], frame["p_p_bar"])
    printed = capsys.readouterr().out
    assert "30 rows written" in printed
    assert "would still need u_c_pct, p_c_bar, q_c_lpm" in printed


def test_a_witsml_file_converts_to_bar_and_litres_per_minute(log_frame, tmp_path, capsys):
    frame = log_frame(20, n_annulus=1).drop(columns=["p_d_bar"])
    names = rig_names(1)
    document = witsml_document(frame, names, si_units(names.values()))
    source = tmp_path / "rig.xml"
    source.write_text(document)
    out = tmp_path / "rig.parquet"
    mapping = tmp_path / "m.toml"
    mapping.write_text(
        "[columns]\n"
        + "".join(
            f'{target} = "{name}"\n'
            for target, name in names.items()
            if target in frame and target != "time_s"
        )
    )
    assert cli.main(["convert", str(source), "-o", str(out), "--mapping", str(mapping)]) == 0
    written = pd.read_parquet(out)
    np.testing.assert_allclose(written["p_a1_bar"], frame["p_a1_bar"], rtol=1e-9)
    np.testing.assert_allclose(written["q_c_lpm"], frame["q_c_lpm"], rtol=1e-9)
    np.testing.assert_allclose(written["time_s"], frame["time_s"], atol=1e-6)
    assert "converted from Pa" in capsys.readouterr().out


def test_convert_writes_only_csv_or_parquet(tmp_log, tmp_path, capsys):
    assert cli.main(["convert", str(tmp_log()), "-o", str(tmp_path / "out.txt")]) == 2
    assert "writes .csv or .parquet" in capsys.readouterr().err


def test_convert_still_refuses_time_running_backwards(tmp_log, log_frame, tmp_path, capsys):
    frame = log_frame(20)
    frame.loc[5, "time_s"] = 0.0
    assert cli.main(["convert", str(tmp_log(frame)), "-o", str(tmp_path / "o.csv")]) == 2
    assert "time" in capsys.readouterr().err
