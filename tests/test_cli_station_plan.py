"""``station --plan`` and ``--current``: the shared plan and forecast, bad values in one line."""

from __future__ import annotations

import pytest

from saliency_landing.cli import main
from saliency_landing.cli.common import UsageError
from saliency_landing.cli.station import parse_current, plan_from_dict, read_plan
from saliency_landing.interfaces.ports import AsvPlan, CurrentForecast

ROUTE = """
waypoints = [[38.6606, -9.2034], [38.6606, -9.2016], [38.6610, -9.2016]]
speed_mps = 0.6
start_time_s = 40
loop = true
"""


def test_a_route_file_becomes_the_plan(tmp_path):
    path = tmp_path / "route.toml"
    path.write_text(ROUTE)
    assert read_plan(str(path)) == AsvPlan(
        sent_time_s=0.0,
        waypoints_latlon_deg=((38.6606, -9.2034), (38.6606, -9.2016), (38.661, -9.2016)),
        speed_mps=0.6,
        start_time_s=40.0,
        loop=True,
    )


def test_an_adrift_table_becomes_an_adrift_plan():
    plan = plan_from_dict({"adrift": True, "start_time_s": -5})
    assert plan == AsvPlan(sent_time_s=0.0, adrift=True, start_time_s=-5.0)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0.1,-0.2", CurrentForecast(0.0, (0.1, -0.2))),
        ("0,0.3,0.05", CurrentForecast(0.0, (0.0, 0.3), 0.05)),
    ],
)
def test_current_option_becomes_the_forecast(text, expected):
    assert parse_current(text) == expected


@pytest.mark.parametrize(
    ("table", "message"),
    [
        (
            {"waypoints": [[0, 0]]},
            "--plan: speed_mps: missing (a route needs it, or adrift = true)",
        ),
        ({"speed_mps": 1.0}, "--plan: waypoints: missing (a route needs it, or adrift = true)"),
        (
            {"waypoints": [], "speed_mps": 1.0},
            "--plan: waypoints = []: must be 1 to 3060 [lat, lon] pairs",
        ),
        (
            {"waypoints": [[0, 0], [91, 0]], "speed_mps": 1.0},
            "--plan: waypoints[1] = [91, 0]: lat must be in [-90, 90], lon in [-180, 180] deg",
        ),
        (
            {"waypoints": [[0, 0, 0]], "speed_mps": 1.0},
            "--plan: waypoints[0] = [0, 0, 0]: must be [lat, lon] in degrees",
        ),
        (
            {"waypoints": [[0, "x"]], "speed_mps": 1.0},
            "--plan: waypoints[0] = 'x': must be a finite number",
        ),
        (
            {"waypoints": [[0, 0]], "speed_mps": -1},
            "--plan: speed_mps = -1: must be a finite number >= 0",
        ),
        (
            {"waypoints": [[0, 0]], "speed_mps": 1, "loop": 1},
            "--plan: loop = 1: must be true or false",
        ),
        (
            {"adrift": True, "waypoints": [[0, 0]]},
            "--plan: waypoints = [[0, 0]]: not with adrift = true",
        ),
        (
            {"adrift": True, "start_time_s": float("nan")},
            "--plan: start_time_s = nan: must be a finite number",
        ),
        (
            {"adrift": True, "speed": 1},
            "--plan: speed = 1: unknown key (one of ('waypoints', 'speed_mps', 'start_time_s', "
            "'loop', 'adrift'))",
        ),
    ],
)
def test_bad_plan_tables_name_the_key_and_value(table, message):
    with pytest.raises(UsageError) as err:
        plan_from_dict(table)
    assert str(err.value) == message


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("0.1", "--current = '0.1': must be EAST,NORTH[,SIGMA], finite numbers (m/s)"),
        ("0.1,x", "--current = '0.1,x': must be EAST,NORTH[,SIGMA], finite numbers (m/s)"),
        ("0.1,nan", "--current = '0.1,nan': must be EAST,NORTH[,SIGMA], finite numbers (m/s)"),
        ("1,2,3,4", "--current = '1,2,3,4': must be EAST,NORTH[,SIGMA], finite numbers (m/s)"),
        ("0.1,0.2,-0.5", "--current = '0.1,0.2,-0.5': SIGMA = -0.5: must be >= 0 m/s"),
    ],
)
def test_bad_current_values_name_the_option_and_value(text, message):
    with pytest.raises(UsageError) as err:
        parse_current(text)
    assert str(err.value) == message


def _station(tmp_path, *extra: str) -> list[str]:
    # nothing is opened before the options are checked: the camera and calibration need not exist
    return [
        "station",
        "--connect",
        "udpout:127.0.0.1:9",
        "--uav-sysid",
        "1",
        "--camera",
        str(tmp_path / "none.mp4"),
        "--calibration",
        str(tmp_path / "none.yaml"),
        "--insecure",
        "--out",
        str(tmp_path / "out"),
        *extra,
    ]


@pytest.mark.parametrize(
    ("content", "extra", "message"),
    [
        (ROUTE.replace("0.6", "-0.6"), (), "speed_mps = -0.6: must be a finite number >= 0"),
        ("waypoints = [", (), "not TOML ("),
        (ROUTE, ("--current", "east,1"), "--current = 'east,1': must be EAST,NORTH[,SIGMA]"),
    ],
)
def test_station_refuses_bad_plan_and_current_in_one_line_exit_2(
    tmp_path, capsys, content, extra, message
):
    path = tmp_path / "route.toml"
    path.write_text(content)
    assert main(_station(tmp_path, "--plan", str(path), *extra)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("saliency-landing: error: ")
    assert message in err[0]
    assert not (tmp_path / "out").exists()


def test_station_refuses_a_missing_plan_file(tmp_path, capsys):
    missing = tmp_path / "no.toml"
    assert main(_station(tmp_path, "--plan", str(missing))) == 2
    assert capsys.readouterr().err.strip() == (
        f"saliency-landing: error: --plan = {str(missing)!r}: "
        "cannot read (No such file or directory)"
    )
