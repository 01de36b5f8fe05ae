"""``flexjoint identify ... --report FILE``: a file that is not a fit report flexjoint wrote
is refused (one line, exit 2, before the fit, the file unchanged) unless ``--force``; a
report flexjoint wrote is replaced; a folder is refused."""

from __future__ import annotations

from flexjoint.cli import main


def _fit(tmp_path, kim_data, report, *extra):
    data = tmp_path / "kim.csv"
    if not data.exists():
        kim_data.to_csv(data)
    return main(["identify", str(data), "--model", "motor", "--report", str(report), *extra])


def test_a_users_file_is_refused_then_forced(tmp_path, kim_data, capsys):
    mine = tmp_path / "notes.html"
    mine.write_text("<html>my lab notes</html>")
    assert _fit(tmp_path, kim_data, mine) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--report" in err and "--force" in err, err
    assert mine.read_text() == "<html>my lab notes</html>"
    assert _fit(tmp_path, kim_data, mine, "--force") == 0
    assert "coherence" in mine.read_text()


def test_a_report_flexjoint_wrote_is_replaced(tmp_path, kim_data, capsys):
    rep = tmp_path / "fit.html"
    assert _fit(tmp_path, kim_data, rep) == 0
    rep.write_text(rep.read_text().replace("coherence", "COHERENCE-EDITED", 1))
    assert _fit(tmp_path, kim_data, rep) == 0  # no --force needed
    assert "COHERENCE-EDITED" not in rep.read_text()


def test_a_folder_is_refused(tmp_path, kim_data, capsys):
    d = tmp_path / "reports"
    d.mkdir()
    assert _fit(tmp_path, kim_data, d) == 2
    assert "it is a folder" in capsys.readouterr().err
