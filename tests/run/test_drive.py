"""qmpc drive without a person: sliders set from Python, and a real headless browser."""

import os
import shutil

import numpy as np
import pytest

from drake_qmpc.errors import ConfigError

CHROMIUM = os.environ.get("QMPC_CHROMIUM", "/usr/bin/chromium")


@pytest.fixture(scope="module")
def meshcat():
    from pydrake.geometry import Meshcat, MeshcatParams

    return Meshcat(MeshcatParams(host="localhost"))


def _driver(meshcat, gait="trot"):
    from drake_qmpc.run.drive import LiveDriver
    from drake_qmpc.run.runner import prepare_scenario

    meshcat.DeleteAddedControls()
    return LiveDriver(prepare_scenario("stand"), meshcat=meshcat, gait=gait)


def _mean_velocity(driver, duration: float, settle: float) -> np.ndarray:
    rows = []
    driver.run(duration=driver.context.get_time() + duration, realtime=0.0,
               on_step=lambda s: rows.append((s.t, *s.v_heading)))
    rows = np.array(rows)
    return rows[rows[:, 0] >= rows[-1, 0] - (duration - settle), 1:].mean(axis=0)


def test_the_robot_follows_the_sliders(meshcat):
    driver = _driver(meshcat)
    assert meshcat.GetSliderValue("v_x [m/s]") == 0.0
    assert "Stop (Esc)" in meshcat.GetButtonNames()
    meshcat.SetSliderValue("v_x [m/s]", 0.4)
    v = _mean_velocity(driver, 2.5, settle=1.5)
    assert driver.command[0] == pytest.approx(0.4) and driver.gait == "trot"
    assert v[0] == pytest.approx(0.4, abs=0.08), v
    assert abs(v[1]) < 0.08 and abs(v[2]) < 0.15
    # A slider beyond the command's limits is clamped by the slider's range.
    meshcat.SetSliderValue("yaw rate [rad/s]", 99.0)
    driver.read_controls()
    assert driver.command[2] == pytest.approx(driver.limits.yaw_rate_max)
    result = driver.result()
    assert not result.fell
    assert result.logs["command"]["x"][-1][0] == pytest.approx(0.4)  # what the loop fixed
    driver.close()


def test_the_e_stop_damps_and_resume_walks_again(meshcat):
    driver = _driver(meshcat, gait="stand")
    assert {"E-stop (X)", "Resume (R)", "Lie down (L)", "Stand up (U)"} <= \
        set(meshcat.GetButtonNames())
    assert driver.step().mode == "locomotion"
    driver.e_stop = True  # as the button (or X) sets it
    assert driver.step().mode == "damping"
    driver.e_stop, driver.request = False, 0  # released, and passive asked for
    assert driver.step().mode == "passive"
    driver.request = 2  # R: locomotion again
    status = driver.step()
    assert status.mode == "locomotion" and not status.fell
    for _ in range(10):
        status = driver.step()
    assert not status.fell
    driver.request = 3  # L: lie down
    assert driver.step().mode == "lie_down"
    driver.request = 4  # U: stand up, then locomotion by itself
    assert driver.step().mode == "stand_up"
    driver.close()


def test_an_unknown_gait_is_refused(meshcat, capsys):
    from drake_qmpc.cli import main

    with pytest.raises(ConfigError, match="--gait: unknown gait 'gallopp'"):
        _driver(meshcat, gait="gallopp")
    assert main(["drive", "--gait", "gallopp"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--gait: unknown gait 'gallopp'" in err[0]
    assert main(["drive", "--duration", "-1"]) == 2


def test_a_robot_by_path_or_on_the_robot_path_drives(tmp_path, monkeypatch, capsys):
    from drake_qmpc.cli import main
    from drake_qmpc.robots.spec import list_robots

    shipped = list_robots()["table1"]
    (tmp_path / "quadruped.urdf").write_bytes((shipped.parent / "quadruped.urdf").read_bytes())
    robot = tmp_path / "mine.yaml"
    robot.write_text(shipped.read_text().replace("name: table1", "name: mine"))
    assert main(["drive", "--robot", str(robot), "--duration", "0.2"]) == 0
    monkeypatch.setenv("DRAKE_QMPC_ROBOT_PATH", str(tmp_path))
    monkeypatch.chdir(tmp_path.parent)  # by its name, from another folder
    assert main(["drive", "--robot", "mine", "--duration", "0.2"]) == 0
    captured = capsys.readouterr()
    assert captured.out.count("qmpc drive: open http://") == 2
    assert "Traceback" not in captured.err


@pytest.mark.skipif(not shutil.which(CHROMIUM) and not os.path.exists(CHROMIUM),
                    reason=f"no chromium at {CHROMIUM} (apt-get install chromium; "
                           "QMPC_CHROMIUM names another)")
def test_a_slider_moved_in_a_real_browser_drives_the_robot(meshcat):
    sync_api = pytest.importorskip("playwright.sync_api",
                                   reason="the playwright package is not installed")
    driver = _driver(meshcat)
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=[
            "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        try:
            page = browser.new_page()
            page.goto(meshcat.web_url())
            field = page.locator("li.cr.number", has_text="v_x").locator("input")
            field.wait_for(timeout=30000)
            field.fill("0.3")
            field.press("Enter")
            for _ in range(100):
                if meshcat.GetSliderValue("v_x [m/s]") == pytest.approx(0.3):
                    break
                page.wait_for_timeout(50)
            assert meshcat.GetSliderValue("v_x [m/s]") == pytest.approx(0.3)
            v = _mean_velocity(driver, 2.0, settle=1.2)
            assert v[0] == pytest.approx(0.3, abs=0.08), v
            # The keyboard: W steps v_x up by 0.1 (the slider moves too); Esc stops.
            page.locator("body").click(position={"x": 200, "y": 300})
            page.keyboard.press("KeyW")
            page.keyboard.press("Escape")
            for _ in range(100):
                driver.read_controls()
                if driver.stopped:
                    break
                page.wait_for_timeout(50)
            assert driver.stopped
            assert driver.command[0] == pytest.approx(0.4)
            t = driver.context.get_time()
            driver.run(duration=t + 5.0, realtime=0.0)
            assert driver.context.get_time() == pytest.approx(t)  # stopped: no step taken
        finally:
            browser.close()
    driver.close()


def test_the_limits_are_the_robots_and_a_weights_file_changes_them(meshcat, tmp_path):
    from drake_qmpc.run.drive import LiveDriver, _drive_scenario

    weights = tmp_path / "limits.yaml"
    weights.write_text("command_limits: {v_x_max: 2.0, height_max: 0.36}\n")
    sc = _drive_scenario(None, "proposed", weights)
    assert sc.command_limits.v_x_max == 2.0 and sc.command_limits.height_max == 0.36
    assert sc.command_limits.height_min == 0.18  # the rest the robot's
    meshcat.DeleteAddedControls()
    driver = LiveDriver(sc, meshcat=meshcat)
    assert driver._range("v_x") == (-0.8, 2.0) and driver._range("height")[1] == 0.36
    driver.close()
