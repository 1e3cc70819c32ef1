"""plan.html in a real headless Chromium (Debian's ``chromium`` + ``chromedriver`` through
selenium): one plan of map A and one browser session for the whole module."""
import io
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from gridplan.cli import main

CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")
WINDOW = (1800, 1300)


def _browser():
    if not (CHROMIUM and CHROMEDRIVER):
        if os.environ.get("CI"):  # .ci/run installs them: their absence there is a failure
            pytest.fail("chromium and chromedriver are not installed")
        pytest.skip("no chromium / chromedriver (apt-get install chromium chromium-driver)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--force-device-scale-factor=1", "--hide-scrollbars", f"--window-size={WINDOW[0]},{WINDOW[1]}"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory):
    """Map A planned by the command (3 robots) with ``--no-html``, then its page written by
    ``gridplan view`` from plan.json (``test_cli`` checks that ``plan`` writes it by default)."""
    import contextlib

    out = tmp_path_factory.mktemp("viewer") / "A"
    assert main(["plan", "--out", str(out), "--robots", "3", "--routings", "4", "--quiet", "--no-html"]) == 0
    assert (out / "plan.png").exists() and not (out / "plan.html").exists()
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["view", str(out)]) == 0
    assert printed.getvalue().strip() == str(out / "plan.html")
    return out


@pytest.fixture(scope="module")
def loaded(plan_dir):
    """The plan read back from plan.json, its map, workspace and raw-map unseen cells made
    again once (``gridplan.plot.plan_layers``) for the tests that draw it."""
    import dataclasses

    from gridplan.plot import plan_layers
    from gridplan.result import Plan

    plan = Plan.load(plan_dir)
    grid, ws, unseen = plan_layers(plan)
    return dataclasses.replace(plan, grid=grid, workspace=ws, raw_unseen_rc=np.argwhere(unseen))


@pytest.fixture(scope="module")
def browser():
    driver = _browser()
    yield driver
    driver.quit()


def _open(driver, path: Path):
    from selenium.webdriver.support.ui import WebDriverWait

    driver.get(path.resolve().as_uri())
    WebDriverWait(driver, 20).until(lambda d: d.execute_script("return !!(window.gridplanViewer && gridplanViewer.ready)"))
    return driver


@pytest.fixture
def page(browser, plan_dir):
    """plan.html of map A, freshly loaded, its console log emptied."""
    _open(browser, plan_dir / "plan.html")
    return browser


def _console(driver):
    return driver.get_log("browser")


def test_page_loads_offline_without_console_errors(page, plan_dir):
    html = (plan_dir / "plan.html").read_text()
    assert "<script src" not in html and "<link rel=\"stylesheet\"" not in html
    errors = [e for e in _console(page) if e["level"] in ("SEVERE", "WARNING")]
    assert not errors, errors
    fetched = page.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name).filter(n => !n.startsWith('data:'))")
    assert fetched == []  # nothing outside the file itself


def test_one_mark_per_guard_one_path_per_robot(page, plan_dir):
    data = json.loads((plan_dir / "plan.json").read_text())
    assert page.execute_script("return document.querySelectorAll('#guards circle.guard').length") == len(data["guards"])
    assert page.execute_script("return document.querySelectorAll('#routes path.route').length") == len(data["robots"])
    # each robot's guards are its colour: the marks of robot 2's stops are robot 2's route colour
    colours = page.execute_script(
        "const r = document.querySelector('#routes path[data-robot=\"2\"]').getAttribute('stroke');"
        "return [r, [...document.querySelectorAll('#guards circle')].map(c => c.getAttribute('fill'))]")
    assert {colours[1][g] for g in data["robots"][1]["guards"]} == {colours[0]}


def test_a_robot_toggle_hides_its_route_and_stops(page, plan_dir):
    from selenium.webdriver.common.by import By

    data = json.loads((plan_dir / "plan.json").read_text())
    route = page.find_element(By.CSS_SELECTOR, '#routes path[data-robot="2"]')
    stop = page.find_elements(By.CSS_SELECTOR, "#guards circle")[data["robots"][1]["guards"][0]]
    box = page.find_element(By.CSS_SELECTOR, 'input[data-robot="2"]')
    label = box.find_element(By.XPATH, "..").text
    assert label.startswith("robot 2: ") and f"{data['robots'][1]['stops']} stops" in label
    assert route.is_displayed() and stop.is_displayed()
    box.click()
    assert not route.is_displayed() and not stop.is_displayed()
    assert page.find_element(By.CSS_SELECTOR, '#routes path[data-robot="1"]').is_displayed()
    box.click()
    assert route.is_displayed()
    page.find_element(By.CSS_SELECTOR, 'input[data-layer="map"]').click()   # a raster layer off
    assert page.execute_script("gridplanViewer.draw(); return gridplanViewer.draws") > 0


def _isolated_stop(driver, data, robot: int):
    """A stop of ``robot`` (1-based) whose mark nothing else covers: (guard, stop number)."""
    for stop, g in enumerate(data["robots"][robot - 1]["guards"], start=1):
        top = driver.execute_script(
            "const c = document.querySelectorAll('#guards circle')[arguments[0]].getBoundingClientRect();"
            "const e = document.elementFromPoint(c.x + c.width / 2, c.y + c.height / 2);"
            "return e && e.dataset.i", g)
        if top is not None and int(top) == g:
            return g, stop
    raise AssertionError(f"every stop of robot {robot} is covered")


def test_hover_shows_the_stops_robot_and_number_and_a_routes_length(page, plan_dir):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    data = json.loads((plan_dir / "plan.json").read_text())
    g, stop = _isolated_stop(page, data, robot=2)
    ActionChains(page).move_to_element(page.find_elements(By.CSS_SELECTOR, "#guards circle")[g]).perform()
    tip = page.find_element(By.ID, "tip")
    assert tip.is_displayed()
    assert f"guard {g}" in tip.text and f"robot 2, stop {stop}" in tip.text
    x, y = data["guards"][g]["x"], data["guards"][g]["y"]
    assert f"({x:.2f}, {y:.2f}) m" in tip.text
    from selenium.webdriver.support.ui import WebDriverWait

    WebDriverWait(page, 10).until(lambda d: "target cells exactly" in tip.text)
    assert page.find_element(By.ID, "coords").text.startswith("x ")
    # a pixel of robot 3's route that no mark covers: its length in the tip
    for a, b in zip(data["robots"][2]["path"], data["robots"][2]["path"][1:]):
        hit = page.execute_script(
            "const [px, py] = gridplanViewer.worldToScreen(arguments[0], arguments[1]);"
            "const r = document.getElementById('view').getBoundingClientRect();"
            "const x = Math.round(r.x + px), y = Math.round(r.y + py), e = document.elementFromPoint(x, y);"
            "return e && e.dataset.robot === '3' ? [x, y] : null", (a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
        if hit:
            break
    else:
        raise AssertionError("robot 3's route is covered everywhere")
    _move_to(page, *hit)
    assert "robot 3" in tip.text and f"{data['robots'][2]['length_m']:.1f} m" in tip.text


def _move_to(driver, x: int, y: int) -> None:
    """The mouse to viewport pixel (x, y), as a user moves it (pointer events)."""
    from selenium.webdriver.common.actions.action_builder import ActionBuilder

    actions = ActionBuilder(driver)
    actions.pointer_action.move_to_location(x, y)
    actions.perform()


def _view_box(driver):
    return [float(v) for v in driver.execute_script("return document.getElementById('vector').getAttribute('viewBox')").split()]


def test_a_guards_cells_are_the_certificates(page, plan_dir, loaded):
    """The page's count of the target cells a guard sees, and of those no other guard sees, is
    the exact relation of ``gridplan.certify`` (``exact_window``)."""
    from gridplan.certify import exact_window

    ws, range_px = loaded.workspace, loaded.certificate["range_px"]
    R = int(np.floor(range_px))
    targets = np.pad(ws.targets & ws.sight_free, R, constant_values=False)

    def seen(g):  # the targets g sees, as padded map cells
        r, c = loaded.guards_rc[g]
        window = exact_window(ws.sight_free, (r, c), range_px) & targets[r:r + 2 * R + 1, c:c + 2 * R + 1]
        return {(r + a, c + b) for a, b in np.argwhere(window)}

    for g in (0, len(loaded.guards_rc) // 2):
        mine = seen(g)
        near = np.flatnonzero(np.abs(loaded.guards_rc - loaded.guards_rc[g]).max(axis=1) <= 2 * R)
        others = set().union(*(seen(k) for k in near if k != g))
        counts = page.execute_script("return gridplanViewer.sight(arguments[0])", int(g))
        assert counts == {"sees": len(mine), "only": len(mine - others)}


def test_wheel_and_drag_change_the_view_box_and_fit_restores_it(page):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.actions.wheel_input import ScrollOrigin
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    view = page.find_element(By.ID, "view")
    fitted = _view_box(page)
    bar = page.find_element(By.ID, "scalebar-label").text
    ActionChains(page).scroll_from_origin(ScrollOrigin.from_element(view), 0, -400).perform()
    # the layers move at once (a transform); the full draw with the new view box follows
    WebDriverWait(page, 5).until(lambda d: _view_box(d) != fitted)
    zoomed = _view_box(page)
    assert zoomed[2] < 0.7 * fitted[2] and zoomed[3] < 0.7 * fitted[3]   # a smaller window of the world
    assert page.find_element(By.ID, "scalebar-label").text != bar
    ActionChains(page).move_to_element(view).click_and_hold().move_by_offset(120, 60).release().perform()
    WebDriverWait(page, 5).until(lambda d: _view_box(d) != zoomed)
    WebDriverWait(page, 5).until(lambda d: d.execute_script("return document.getElementById('stack').style.transform") == "")
    panned = _view_box(page)
    scale = view.size["width"] / zoomed[2]
    assert panned[0] == pytest.approx(zoomed[0] - 120 / scale, abs=2 / scale)
    assert panned[1] == pytest.approx(zoomed[1] - 60 / scale, abs=2 / scale)
    page.find_element(By.ID, "fit").click()
    page.execute_script("gridplanViewer.draw()")
    assert _view_box(page) == pytest.approx(fitted)


def test_zooming_out_shows_the_overview_and_in_the_full_resolution(page):
    levels = page.execute_script("return gridplanViewer.data.layers.map.levels.map(l => l.factor)")
    assert levels == [1, 2]   # map A: 1280 x 800 cells, an overview of at most 1024 a side
    page.execute_script("gridplanViewer.fit(); gridplanViewer.zoomAt(0, 0, 1 / 3); gridplanViewer.draw()")
    assert page.execute_script("return gridplanViewer.levelShown") == 2
    page.execute_script("gridplanViewer.zoomAt(100, 100, 20); gridplanViewer.draw()")
    page.execute_script("return new Promise(r => setTimeout(r, 300))")
    page.execute_script("gridplanViewer.draw()")
    assert page.execute_script("return gridplanViewer.levelShown") == 1


def _png_transform(plan):
    """plan.png's figure as ``gridplan.outputs`` makes it (``plan_figure``): the world -> pixel
    transform of its axes in the saved image (pixels from the top left) and the image's bytes."""
    from gridplan.outputs import plan_figure
    from gridplan.plot import SAVE_DPI

    with plan_figure(plan) as (fig, ax, bbox):
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=SAVE_DPI, bbox_inches=bbox)
        transform, dpi = ax.transData.frozen(), fig.dpi

    def to_pixels(xy):
        d = transform.transform(np.asarray(xy, dtype=float)) / dpi
        return np.stack([(d[:, 0] - bbox.x0) * SAVE_DPI, (bbox.y1 - d[:, 1]) * SAVE_DPI], axis=1)

    return to_pixels, buf.getvalue()


def test_screenshot_guards_at_plan_png_pixels(browser, plan_dir, loaded):
    """The page shown at plan.png's scale: each guard's mark lies at its pixel of plan.png
    (relative to the map's corner) within 2 px, in both images the robot's colour there."""
    import matplotlib.image as mpimg
    from selenium.webdriver.common.by import By

    data = json.loads((plan_dir / "plan.json").read_text())
    to_png, png_bytes = _png_transform(loaded)
    png = mpimg.imread(plan_dir / "plan.png")[..., :3]
    assert mpimg.imread(io.BytesIO(png_bytes)).shape[:2] == png.shape[:2]   # the same figure as plan.png
    W, H, res = data["map"]["width_px"], data["map"]["height_px"], data["map"]["resolution_m"]
    x0, y0 = data["map"]["origin"][:2]
    x1, y1 = x0 + W * res, y0 + H * res
    corner_png, far_png = to_png([[x0, y1], [x1, y0]])
    px_per_m = (far_png[0] - corner_png[0]) / (x1 - x0)
    assert (far_png[1] - corner_png[1]) / (y1 - y0) == pytest.approx(px_per_m, rel=1e-3)

    _open(browser, plan_dir / "plan.html")
    browser.execute_script(f"gridplanViewer.setView({x0 - 20 / px_per_m}, {-y1 - 20 / px_per_m}, {px_per_m})")
    for layer in ("map", "targets", "dropped", "unseen"):   # guards on a blank page
        browser.find_element(By.CSS_SELECTOR, f'input[data-layer="{layer}"]').click()
    browser.execute_script("document.querySelectorAll('#routes path').forEach(p => p.style.display = 'none');"
                           "gridplanViewer.draw()")
    centres = np.array(browser.execute_script(
        "const v = document.getElementById('view').getBoundingClientRect();"
        "return [...document.querySelectorAll('#guards circle')].map(c => { const r = c.getBoundingClientRect();"
        " return [r.x + r.width / 2 - v.x, r.y + r.height / 2 - v.y]; })"))
    corner_page = np.array(browser.execute_script(f"return gridplanViewer.worldToScreen({x0}, {y1})"))
    guards_xy = np.array([[g["x"], g["y"]] for g in data["guards"]])
    on_png = to_png(guards_xy) - corner_png
    on_page = centres - corner_page
    assert np.abs(on_page - on_png).max() <= 2.0
    assert np.allclose(corner_page, [20, 20], atol=0.5)
    # the pixels: the screenshot (a PNG of the viewport) and plan.png show the robot's colour there
    shot = mpimg.imread(io.BytesIO(browser.get_screenshot_as_png()))[..., :3]
    view = browser.find_element(By.ID, "view").rect
    robot_of = {g: k for k, r in enumerate(data["robots"]) for g in r["guards"]}
    colours = {k: np.array([int(r["colour"][i:i + 2], 16) for i in (1, 3, 5)]) / 255 for k, r in enumerate(
        browser.execute_script("return gridplanViewer.data.robots"))}
    hits_page = hits_png = 0
    for g, (p, q) in enumerate(zip(on_page + corner_page, on_png + corner_png)):
        want = colours[robot_of[g]]
        sx, sy = int(round(p[0] + view["x"])), int(round(p[1] + view["y"]))
        hits_page += np.abs(shot[sy, sx] - want).max() < 0.08
        hits_png += np.abs(png[int(round(q[1])), int(round(q[0]))] - want).max() < 0.08
    # overlapping marks hide a few of each other (in different orders in the two pictures)
    assert hits_page >= 0.9 * len(data["guards"]) and hits_png >= 0.9 * len(data["guards"])


def test_zones_and_floors_show_when_the_plan_has_them(browser, plan_dir, loaded, tmp_path):
    """A workspace with zones (``ws.zones.keepout`` / ``.ignore`` masks, ``gridplan.zones``)
    gives two more raster layers with their toggles; plan.json's ``floors`` a selector that
    shows each floor's guards and routes only."""
    import dataclasses
    import types

    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    from gridplan.viewer import render_html

    shape = loaded.grid.shape
    keepout, ignore = np.zeros(shape, bool), np.zeros(shape, bool)
    keepout[100:200, 100:300] = True
    ignore[400:450, 600:700] = True
    zones = types.SimpleNamespace(keepout=keepout, ignore=ignore)
    ws = types.SimpleNamespace(**(vars(loaded.workspace) | {"zones": zones, "raw_targets": loaded.workspace.reachable & ~ignore}))
    data = json.loads((plan_dir / "plan.json").read_text())
    data["floors"] = [{"name": "ground"}, {"name": "first"}]
    data["guards"][0]["floor"] = 1
    data["robots"][2]["floor"] = "first"
    page = tmp_path / "plan.html"
    page.write_bytes(render_html(dataclasses.replace(loaded, workspace=ws), data))
    _open(browser, page)
    layers = browser.execute_script("return Object.entries(gridplanViewer.data.layers).map(([k, v]) => [k, v.label])")
    assert layers[-2:] == [["ignore", f"ignore zones ({int((ignore & loaded.grid.free).sum())} cells)"],
                           ["keepout", f"keepout zones ({keepout.sum()} cells)"]]
    box = browser.find_element(By.CSS_SELECTOR, 'input[data-layer="keepout"]')
    assert box.find_element(By.XPATH, "..").text.startswith("keepout zones")
    box.click()
    assert browser.execute_script("gridplanViewer.draw(); return gridplanViewer.draws") > 0
    guard = browser.find_elements(By.CSS_SELECTOR, "#guards circle")[0]
    route = browser.find_element(By.CSS_SELECTOR, '#routes path[data-robot="3"]')
    assert not guard.is_displayed() and not route.is_displayed()
    select = Select(browser.find_element(By.ID, "floor"))
    assert [o.text for o in select.options] == ["ground", "first"]
    select.select_by_index(1)
    assert guard.is_displayed() and route.is_displayed()
    assert browser.find_element(By.CSS_SELECTOR, '#routes path[data-robot="1"]').is_displayed()  # no floor: on every one
    assert not [e for e in _console(browser) if e["level"] == "SEVERE"]


def test_view_names_a_missing_or_wrong_map_and_writes_nothing(plan_dir, tmp_path, capsys):
    from gridplan.errors import MapError
    from gridplan.maps import default_map_path
    from gridplan.view import write_page

    data = json.loads((plan_dir / "plan.json").read_text())
    data["map"]["source"] = str(tmp_path / "gone.yaml")
    (tmp_path / "plan.json").write_text(json.dumps(data))
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "gone.yaml" in err and "--map" in err
    assert not (tmp_path / "plan.html").exists()
    with pytest.raises(MapError, match="px map"):
        write_page(tmp_path, default_map_path().with_name("B.yaml"))
    assert not (tmp_path / "plan.html").exists()


def test_the_plans_warnings_head_the_page(browser, plan_dir, loaded, tmp_path):
    """Every line of ``Plan.warnings`` (``gridplan.alerts``) is on the page, before the figures."""
    import dataclasses

    from selenium.webdriver.common.by import By

    from gridplan.viewer import render_html

    warned = dataclasses.replace(loaded, warnings=("the guards see only 0.5 of the raw map", "second"))
    data = json.loads((plan_dir / "plan.json").read_text())
    page = tmp_path / "plan.html"
    page.write_bytes(render_html(warned, data))
    _open(browser, page)
    rows = [e.text for e in browser.find_elements(By.CSS_SELECTOR, "#summary div")]
    assert rows[:2] == ["warning: the guards see only 0.5 of the raw map", "warning: second"]
    assert rows[2].startswith("coverage ") and len(browser.find_elements(By.CSS_SELECTOR, "#summary .warning")) == 2
    _open(browser, plan_dir / "plan.html")          # map A's own plan warns of nothing
    assert not browser.find_elements(By.CSS_SELECTOR, "#summary .warning")
