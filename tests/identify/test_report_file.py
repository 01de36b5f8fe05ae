"""``flexjoint identify ... --report FILE``: a file that is not a fit report flexjoint wrote
is refused (one line, exit 2, before the fit, the file unchanged) unless ``--force``; a
report flexjoint wrote is replaced; a folder is refused.  The page comes from its template:
its content, and a hostile text in any field shown as text."""

from __future__ import annotations

import math

import pytest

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


HOSTILE = ("<script>alert(1)</script>", "\"'><img src=x onerror=1>")
ESCAPED = ("&lt;script&gt;alert(1)&lt;/script&gt;", "&#34;&#39;&gt;&lt;img src=x onerror=1&gt;")


def _hostile_pages(text):
    """(what, page) with ``text`` in one field of the fit report each."""
    from flexjoint.identify.report import render_fit_report
    from flexjoint.identify.result import Identification

    def page(model="motor", estimates=None, warnings=(), info=None, title="t", source="s"):
        r = Identification(
            model, estimates or {"Bn": 2.3}, {"Bn": (2.2, 2.4)}, list(warnings), info=info or {}
        )
        return render_fit_report([r], title, source)

    return [
        ("title", page(title=text)),
        ("data source", page(source=text)),
        ("model", page(model=text)),
        ("parameter name", page(estimates={text: 1.0})),
        ("warning", page(warnings=[text])),
        ("detail name", page(info={text: 1.0})),
        ("detail value", page(info={"channel": text})),
    ]


@pytest.mark.parametrize("i", range(len(HOSTILE)))
def test_a_hostile_text_in_every_field_of_the_fit_report_is_escaped(i):
    for what, page in _hostile_pages(HOSTILE[i]):
        assert HOSTILE[i] not in page and "<img src=x" not in page, what
        assert "alert(1)</script>" not in page, what
        assert ESCAPED[i] in page, what


def test_the_fit_report_shows_its_content():
    from flexjoint.identify.report import GENERATOR, render_fit_report
    from flexjoint.identify.result import Identification

    r = Identification(
        "motor",
        {"Bn": 2.3, "Dn": math.nan},
        {"Bn": (2.2, 2.4)},
        ["Dn: the data's band is too narrow"],
        info={"Ts": 0.001, "kind": "zoh", "toml_extra": {}, "skip": [1]},
    )
    page = render_fit_report([r], "Kim's fit", "kim.csv")
    assert page.startswith(f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8>{GENERATOR}")
    assert "<title>Kim&#39;s fit</title>" in page and "<h1>Kim&#39;s fit</h1>" in page
    assert "<p class=note>data: kim.csv</p>" in page and "<h2>motor model</h2>" in page
    row = "<tr><td><code>Bn</code></td><td class=num>2.3</td><td class=num>[2.2, 2.4]</td></tr>"
    assert row in page
    assert "<td class=num>not determined</td>" in page
    assert "<li class=no>Dn: the data&#39;s band is too narrow</li>" in page
    assert "<tr><td><code>Ts</code></td><td>0.001</td></tr>" in page
    assert "<tr><td><code>kind</code></td><td>zoh</td></tr>" in page
    assert "toml_extra" not in page and "skip" not in page
    assert "<pre># flexjoint identify: motor model" in page and "Bn = 2.3  # [2.2, 2.4]" in page
    assert "table{border-collapse:collapse" in page  # the report's style
