"""The file follower: complete lines only, a partial line waits, truncation and replacement noticed."""

from __future__ import annotations

import os

from drilldiag.live.follower import FileFollower


def test_a_partial_last_line_waits_for_its_newline(tmp_path):
    path = tmp_path / "log.csv"
    path.write_bytes(b"a,b\n1,")
    follower = FileFollower(path)
    assert follower.read().lines == ("a,b",)
    assert follower.read().lines == ()
    with open(path, "ab") as f:
        f.write(b"2\r\n3,4\n5")
    got = follower.read()
    assert got.lines == ("1,2", "3,4") and got.restarted == ""


def test_a_missing_file_gives_no_lines_until_it_appears(tmp_path):
    path = tmp_path / "later.csv"
    follower = FileFollower(path)
    assert follower.read().lines == ()
    path.write_text("a,b\n")
    assert follower.read().lines == ("a,b",)


def test_a_truncated_file_is_read_again_from_its_start_and_said(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("a,b\n1,2\n3,4\n")
    follower = FileFollower(path)
    follower.read()
    with open(path, "w") as f:  # same inode, shorter
        f.write("a,b\n9,9\n")
    got = follower.read()
    assert got.lines == ("a,b", "9,9")
    assert "truncated" in got.restarted and str(path) in got.restarted


def test_a_replaced_file_is_noticed_even_when_longer(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("a,b\n1,2\n")
    follower = FileFollower(path)
    follower.read()
    new = tmp_path / "new.csv"
    new.write_text("a,b\n5,6\n7,8\n9,0\n")
    os.replace(new, path)
    got = follower.read()
    assert got.lines == ("a,b", "5,6", "7,8", "9,0")
    assert "replaced" in got.restarted
    assert follower.read() == type(got)(())
