"""Reading logs: units, round trips, and one-line errors naming the column or the row."""

from __future__ import annotations

import numpy as np
import pytest

from flexjoint.identify.data import DataError, MeasuredData, concat, load_data, parse_units


def _csv(path, header, rows):
    path.write_text(header + "\n" + "\n".join(",".join(str(x) for x in r) for r in rows) + "\n")
    return path


def _good_rows(n=300):
    return [(k * 1e-3, 0.1 * k, 0.001 * k) for k in range(n)]


def test_units_in_the_header_and_by_option(tmp_path):
    p = _csv(
        tmp_path / "a.csv",
        "t [ms],tau_m [mNm],theta [deg]",
        [(k, 1000.0, 180.0) for k in range(300)],
    )
    d = load_data(p)
    assert d.Ts == pytest.approx(1e-3) and d.u[0] == pytest.approx(1.0)
    assert d.theta[0] == pytest.approx(np.pi)
    p2 = _csv(tmp_path / "b.csv", "t,u,theta", [(k * 1e-3, 1.0, 90.0) for k in range(300)])
    assert load_data(p2, units="theta=deg").theta[0] == pytest.approx(np.pi / 2)


def test_csv_and_parquet_round_trip(tmp_path, stick_data):
    stick_data.to_csv(tmp_path / "s.csv")
    stick_data.to_parquet(tmp_path / "s.parquet")
    for name in ("s.csv", "s.parquet"):
        d = load_data(tmp_path / name)
        assert sorted(d.columns()) == sorted(stick_data.columns())
        assert np.allclose(d.q, stick_data.q, rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize(
    "header, rows, match",
    [
        ("t,torque,theta", _good_rows(), r"column 'u' \(or 'tau_m'\).*columns: t, torque, theta"),
        ("t,u,thet", _good_rows(), r"column 'theta'.*did you mean 'thet'"),
        ("t,u,theta", _good_rows()[:10], r"column 't': got 10 samples, expected at least 256"),
        ("t,u,theta [furlong]", _good_rows(), r"column 'theta \[furlong\]' unit: got 'furlong'"),
        ("t,u [deg],theta", _good_rows(), r"unit: got 'deg', expected a torque unit"),
    ],
)
def test_bad_columns_are_one_line(tmp_path, header, rows, match):
    p = _csv(tmp_path / "x.csv", header, rows)
    with pytest.raises(DataError, match=match) as e:
        load_data(p)
    assert "\n" not in str(e.value) and str(e.value).startswith("x.csv: ")


def test_bad_rows_are_named(tmp_path):
    rows = _good_rows()
    rows[40] = (rows[38][0], 1.0, 0.0)
    with pytest.raises(DataError, match=r"column 't', row 41: got t = 0.038 s after 0.039 s"):
        load_data(_csv(tmp_path / "a.csv", "t,u,theta", rows))
    rows = _good_rows()
    rows[7] = (rows[7][0], "nan", rows[7][2])
    with pytest.raises(DataError, match=r"column 'u', row 8: got nan, expected a finite number"):
        load_data(_csv(tmp_path / "c.csv", "t,u,theta", rows))
    rows = _good_rows()
    rows[9] = (rows[9][0], rows[9][1], "inf")
    with pytest.raises(DataError, match=r"column 'theta', row 10: got inf"):
        load_data(_csv(tmp_path / "d.csv", "t,u,theta", rows))
    rows = _good_rows()
    rows[3] = (rows[3][0], "abc", rows[3][2])
    with pytest.raises(DataError, match=r"column 'u', row 4: got 'abc', expected a number"):
        load_data(_csv(tmp_path / "e.csv", "t,u,theta", rows))


def test_other_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_data(tmp_path / "missing.csv")
    with pytest.raises(DataError, match="a .csv or .parquet file"):
        load_data(_csv(tmp_path / "x.json", "t,u,theta", _good_rows()))
    with pytest.raises(DataError, match=r"units: column 'omega'"):
        parse_units("omega=rad")
    with pytest.raises(DataError, match="COLUMN=UNIT"):
        parse_units("theta")


def test_concat_shifts_time_and_segments():
    a = MeasuredData.from_columns(
        {"t": np.arange(300) * 1e-3, "u": np.ones(300), "theta": np.zeros(300)},
        meta={"segments": [("x", 0.0, 0.1)]},
    )
    c = concat([a, a])
    assert len(c) == 600 and np.allclose(np.diff(c.t), 1e-3)
    assert c.meta["segments"][1] == ("x", pytest.approx(0.3), pytest.approx(0.4))


def test_uneven_stamps_are_kept_and_reported(tmp_path):
    rows = _good_rows()
    rows = [(r[0] + (0.0005 if i > 100 else 0.0), r[1], r[2]) for i, r in enumerate(rows)]
    d = load_data(_csv(tmp_path / "b.csv", "t,u,theta", rows))
    assert d.uneven
    st = d.stamp_stats()
    assert st["max_step_s"] == pytest.approx(0.0015) and st["gaps"] == 0
    e = d.resampled()
    assert not e.uneven and e.t[1] - e.t[0] == pytest.approx(d.Ts)
    assert e.meta["resampled"]["max_step_s"] == pytest.approx(0.0015)


def test_resampling_holds_the_command_and_interpolates_the_angle():
    t = np.array([0.0, 0.001, 0.0025, 0.003, 0.004, 0.005])
    d = MeasuredData(t=t, u=np.arange(6.0), theta=10 * t)
    e = d.resampled()
    assert np.allclose(e.t, [0.0, 0.001, 0.002, 0.003, 0.004, 0.005])
    assert list(e.u) == [0.0, 1.0, 1.0, 3.0, 4.0, 5.0]  # in force at each stamp
    assert np.allclose(e.theta, 10 * e.t)


def test_velocity_columns_with_units(tmp_path):
    rows = [(k * 1e-3, 0.0, 0.0, 60.0) for k in range(300)]
    d = load_data(_csv(tmp_path / "v.csv", "t,u,theta,dtheta [rpm]", rows))
    assert d.dtheta is not None and d.dtheta[0] == pytest.approx(2 * np.pi)
    assert d.units["dtheta"] == "rpm"


def test_check_increasing_names_the_first_step_back():
    """The one check of increasing times (CSV/Parquet logs and bag topics): the first
    sample not after the one before it, counted from 1, in the caller's words."""
    from flexjoint.identify.data import check_increasing

    check_increasing(np.array([0.0, 0.1, 0.3]), "f.csv: column 't'", "row", "t = ", "x")
    with pytest.raises(DataError) as e:
        check_increasing(
            np.array([0.0, 0.1, 0.1, 0.05]), "f.csv: column 't'", "row", "t = ", "rising"
        )
    assert str(e.value) == "f.csv: column 't', row 3: got t = 0.1 s after 0.1 s, expected rising"
    with pytest.raises(DataError) as e:
        check_increasing(
            np.array([2.0, 1.0]), "b: topic /j", "message", "header stamp ", "up", ".9f"
        )
    assert str(e.value) == (
        "b: topic /j, message 2: got header stamp 1.000000000 s after 2.000000000 s, expected up"
    )
