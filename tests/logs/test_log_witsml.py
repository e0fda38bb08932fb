"""WITSML 1.4.1 logs: documents written from canonical tables read back to the same numbers; every
malformed, depth-indexed or hostile document refused with a message naming the file and what is wrong."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from witsml_documents import rig_names, si_units, witsml_document

from drilldiag.errors import LogError
from drilldiag.logs import read_log
from drilldiag.logs.mapping import parse_mapping
from drilldiag.logs.witsml import read_witsml

N = 300
PERIOD_S = 1.0


@pytest.fixture
def canonical(log_frame):
    return log_frame(n=N, period_s=PERIOD_S)


def _names_only_mapping(names: dict[str, str]):
    """A mapping that gives channel names only: the units come from the WITSML file."""
    return parse_mapping({"columns": {c: n for c, n in names.items()}}, "rig.toml")


def test_si_document_reads_back_as_the_canonical_table(canonical):
    names = rig_names(4)
    doc = witsml_document(canonical, names, si_units(list(names.values())))
    log = read_log(doc.encode(), mapping=_names_only_mapping(names), name="rig.xml")
    for column in canonical.columns:
        np.testing.assert_allclose(log.frame[column], canonical[column], rtol=1e-9, atol=1e-9, err_msg=column)
    assert log.sample_period_s == pytest.approx(PERIOD_S)
    assert any("ISO-8601" in n for n in log.notices)
    assert any("p_p_bar converted from Pa" in n for n in log.notices)
    assert any("q_c_lpm converted from m3/s" in n for n in log.notices)


def test_null_values_of_the_log_and_of_a_curve_are_missing(canonical):
    frame = canonical.copy()
    frame.loc[10, "p_c_bar"] = np.nan  # written as the log's nullValue -999.25
    frame.loc[20, "q_c_lpm"] = -60000.0  # written as -1.0 m3/s: MFOA's own nullValue, spelled -1
    names = rig_names(4)
    doc = witsml_document(frame, names, si_units(list(names.values())), curve_nulls={"MFOA": "-1"})
    table, _ = read_witsml(doc.encode(), "rig.xml")
    assert np.isnan(table.loc[10, "CHKP"])
    assert np.isnan(table.loc[20, "MFOA"])
    assert np.isfinite(table.drop(index=[10, 20])[["CHKP", "MFOA"]].to_numpy()).all()


def test_units_fall_back_to_the_curve_headers_and_elapsed_time_in_ms(canonical):
    frame = canonical.copy()
    frame["time_s"] = frame["time_s"] * 1000.0  # written in ms
    names = rig_names(4)
    units = {**si_units(list(names.values())), "TIME": ("ms", 1.0)}
    doc = witsml_document(frame, names, units, index_type="elapsed time", unit_list=False)
    _, file_units = read_witsml(doc.encode(), "rig.xml")
    assert file_units["TIME"] == "ms" and file_units["SPPA"] == "Pa" and file_units["MFIA"] == "m3/s"
    log = read_log(doc.encode(), mapping=_names_only_mapping(names), name="rig.xml")
    np.testing.assert_allclose(log.time_s, canonical["time_s"], rtol=1e-12)


def test_depth_indexed_log_is_refused(canonical):
    doc = witsml_document(canonical, {}, {}, index_type="measured depth")
    with pytest.raises(
        LogError, match=r"depth\.xml: the log is depth-indexed \(measured depth\), not a time"
    ):
        read_log(doc.encode(), name="depth.xml")


def test_two_logs_in_one_document_are_refused(canonical):
    doc = witsml_document(canonical.head(5), {}, {}, extra_logs=1)
    with pytest.raises(LogError, match="more than one <log>"):
        read_witsml(doc.encode(), "two.xml")


def test_row_with_a_missing_value_names_the_row(canonical):
    doc = witsml_document(canonical.head(5), {}, {})
    rows = doc.split("<data>")
    rows[3] = rows[3].split(",", 1)[1]  # third data row loses its first cell
    with pytest.raises(
        LogError, match=r"bad\.xml: data row 3 of <logData> has \d+ values, <mnemonicList> names"
    ):
        read_witsml("<data>".join(rows).encode(), "bad.xml")


def test_text_in_a_number_column_names_its_row(canonical):
    names = rig_names(4)
    doc = witsml_document(canonical.head(20), names, si_units(list(names.values())))
    rows = doc.split("<data>")
    cells = rows[5].split(",")
    cells[4] = "n/a"  # SPPA of data row 5
    rows[5] = ",".join(cells)
    with pytest.raises(LogError, match=r"data row 5 of <logData>"):
        read_log("<data>".join(rows).encode(), mapping=_names_only_mapping(names), name="text.xml")


def test_truncated_document_is_refused_with_its_line(canonical):
    doc = witsml_document(canonical.head(50), {}, {})
    cut = doc[: len(doc) // 2]
    line = cut.count("\n") + 1
    with pytest.raises(LogError, match=rf"cut\.xml: not well-formed XML at line {line}, .*cut off"):
        read_witsml(cut.encode(), "cut.xml")


BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE lolz [
 <!ENTITY lol "lol">
 <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
 <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
 <!ENTITY lol9 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
]>
<logs xmlns="http://www.witsml.org/schemas/1series"><log><name>&lol9;</name></log></logs>
"""

EXTERNAL_ENTITY = """<?xml version="1.0"?>
<!DOCTYPE logs [<!ENTITY secret SYSTEM "file:///etc/passwd">]>
<logs xmlns="http://www.witsml.org/schemas/1series"><log><name>&secret;</name></log></logs>
"""


@pytest.mark.parametrize("document", [BILLION_LAUGHS, EXTERNAL_ENTITY], ids=["billion-laughs", "xxe"])
def test_hostile_xml_is_refused_before_expansion(document, tmp_path):
    path = tmp_path / "hostile.xml"
    path.write_text(document)
    with pytest.raises(LogError, match=r"hostile\.xml: refused: the XML declares") as caught:
        read_log(path)
    assert "root:" not in str(caught.value)


def test_a_document_type_declaration_is_refused_even_without_entities(canonical):
    """docs/log_formats.md: the parser forbids document type declarations, not only entities; a valid
    WITSML log that carries a plain <!DOCTYPE logs> (nothing to expand) is refused all the same."""
    doc = witsml_document(canonical.head(5), {}, {})
    assert read_witsml(doc.encode(), "plain.xml")[0].shape[0] == 5, "the log reads without the DOCTYPE"
    declared = doc.replace("?>\n", "?>\n<!DOCTYPE logs>\n", 1)
    with pytest.raises(LogError, match=r"doctype\.xml: refused: the XML declares dtd content"):
        read_witsml(declared.encode(), "doctype.xml")


@pytest.mark.parametrize("data", [b"", b"   \n", b"TIME,SPPA\n0,1\n"], ids=["empty", "blank", "csv"])
def test_empty_or_not_xml(data):
    with pytest.raises(LogError, match=r"x\.xml: the file is empty or is not XML"):
        read_witsml(data, "x.xml")


def test_not_a_witsml_document():
    with pytest.raises(LogError, match=r"x\.xml: no <log> element"):
        read_witsml(b"<?xml version='1.0'?><well><name>A</name></well>", "x.xml")


def test_missing_index_type_is_refused(canonical):
    doc = witsml_document(canonical.head(5), {}, {}).replace("<indexType>date time</indexType>", "")
    with pytest.raises(LogError, match="<indexType> is 'missing'"):
        read_witsml(doc.encode(), "x.xml")


def test_large_document_is_read_in_chunks(canonical):
    """More rows than one conversion chunk: the chunks join in order."""
    from drilldiag.logs import witsml

    frame = pd.concat([canonical] * 3, ignore_index=True)
    frame["time_s"] = np.arange(len(frame)) * PERIOD_S
    doc = witsml_document(frame, {}, {}, index_type="elapsed time").encode()
    previous, witsml.CHUNK_ROWS = witsml.CHUNK_ROWS, 128
    try:
        table, _ = read_witsml(doc, "big.xml")
    finally:
        witsml.CHUNK_ROWS = previous
    np.testing.assert_array_equal(table["time_s"].to_numpy(float), frame["time_s"].to_numpy())
    np.testing.assert_allclose(table["p_p_bar"].to_numpy(float), frame["p_p_bar"], rtol=1e-15)


def test_index_cell_that_is_no_timestamp_names_its_row(canonical):
    doc = witsml_document(canonical.head(10), {}, {})
    rows = doc.split("<data>")
    rows[7] = "yesterday" + rows[7][rows[7].index(",") :]
    with pytest.raises(
        LogError, match=r"index time_s of data row 7 of <logData> is not an ISO-8601 timestamp"
    ):
        read_witsml("<data>".join(rows).encode(), "t.xml")
