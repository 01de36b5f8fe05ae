"""``flexjoint export c|filter --out``: a folder of the user's is refused (one line, exit
2, nothing changed); ``--force`` writes only the three generated files into it; the
next export into the folder replaces its namesakes as one set and keeps the others."""

from __future__ import annotations

import os

from flexjoint.cli import main

FILTER = ["export", "filter", "--num", "1", "--den", "1", "-0.5", "--dt", "0.1"]


def test_a_firmware_folder_is_refused_then_forced(tmp_path, capsys):
    fw = tmp_path / "firmware"
    fw.mkdir()
    (fw / "main.c").write_text("int main(void) { return 0; }\n")
    (fw / "filter.h").write_text("/* the user's own header */\n")
    assert main(FILTER + ["--out", str(fw)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "firmware" in err and "--force" in err, err
    assert sorted(os.listdir(fw)) == ["filter.h", "main.c"]
    assert (fw / "filter.h").read_text() == "/* the user's own header */\n"
    assert main(FILTER + ["--out", str(fw), "--force"]) == 0
    assert (fw / "main.c").read_text() == "int main(void) { return 0; }\n"
    assert sorted(os.listdir(fw)) == [
        ".flexjoint",
        "filter.c",
        "filter.h",
        "filter_test.c",
        "main.c",
    ]
    assert "flexjoint" in (fw / "filter.h").read_text()
    assert sorted(os.listdir(tmp_path)) == ["firmware"]


def test_exports_sit_side_by_side_and_replace_their_namesakes(tmp_path, capsys):
    out = tmp_path / "gen"
    assert main(FILTER + ["--out", str(out), "--name", "lp"]) == 0
    first = (out / "lp.h").read_text()
    assert main(FILTER + ["--out", str(out), "--name", "lp2"]) == 0
    assert sorted(os.listdir(out)) == [
        ".flexjoint",
        "lp.c",
        "lp.h",
        "lp2.c",
        "lp2.h",
        "lp2_test.c",
        "lp_test.c",
    ]
    assert main(["export", "filter", "--num", "1", "--den", "1", "-0.25", "--dt", "0.1",
                 "--out", str(out), "--name", "lp"]) == 0  # fmt: skip
    assert (out / "lp.h").read_text() != first and len(os.listdir(out)) == 7
    assert sorted(os.listdir(tmp_path)) == ["gen"]


def test_out_naming_a_file_is_refused(tmp_path, capsys):
    f = tmp_path / "f.c"
    f.write_text("x")
    assert main(FILTER + ["--out", str(f)]) == 2
    assert "expected a folder" in capsys.readouterr().err and f.read_text() == "x"
