"""Pictures, GLB export, the HTML viewer and the ablation report: real renders, checked by their pixels;
the viewer and the report are opened in headless Chromium (screenshot checked, network watched)."""

from __future__ import annotations

import shutil
import socket
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest
import trimesh

from gbc_framework.config import build_config
from gbc_framework.meshio import load_object
from gbc_framework.output import write_result
from gbc_framework.pipeline import Pipeline
from gbc_framework.render import export_glb, render_png
from gbc_framework.scene import CONTACT, HIGHLIGHT, LAYERS, SceneError, load_scene
from gbc_framework.viewer import write_viewer

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _image(path: Path) -> np.ndarray:
    import matplotlib.image as mpimg

    img = mpimg.imread(str(path))
    return (img[..., :3] * 255).astype(np.int32) if img.dtype != np.uint8 else img[..., :3].astype(np.int32)


def _share(img: np.ndarray, rgb) -> float:
    """Fraction of pixels with the hue of ``rgb`` (shading scales a colour, so compare directions)."""
    v = img.astype(float)
    t = np.asarray(rgb, dtype=float)
    norm = np.linalg.norm(v, axis=-1)
    cos = (v @ t) / np.maximum(norm * np.linalg.norm(t), 1e-9)
    return float(((cos > 0.995) & (norm > 60)).mean())


@pytest.fixture(scope="module")
def mug_result(tmp_path_factory, mug_path):
    from gbc_framework.manager import PluginManager

    pm = PluginManager(autoload=False)
    out = tmp_path_factory.mktemp("mug")
    result = Pipeline(
        build_config({"stages": {"closure": {"plugin": "prop1", "params": {"max_seconds": 0.3}}}}, pm), pm
    ).run(load_object(mug_path))
    json_path, _ = write_result(result, out)
    return pm, json_path, result


@pytest.fixture(scope="module")
def hand_result(tmp_path_factory):
    from gbc_framework.manager import PluginManager

    pm = PluginManager(autoload=False)
    out = tmp_path_factory.mktemp("hand")
    mesh = out / "cylinder.ply"
    trimesh.creation.cylinder(radius=0.025, height=0.16, sections=48).export(mesh)
    stages = {
        "segmenter": {"plugin": "whole"},
        "primitives": {"plugin": "superquadric"},
        "selector": {"plugin": "largest"},
        "closure": {"plugin": "prop1", "params": {"max_seconds": 0.3}},
        "hand": {"plugin": "rlg", "params": {"hand": "dlr"}},
        "approach": {"plugin": "ompl"},
        "check": {"plugin": "mujoco"},
    }
    result = Pipeline(build_config({"stages": stages, "seed": 3}, pm), pm).run(load_object(mesh))
    assert result.hand.success and result.approach.found
    json_path, _ = write_result(result, out / "run")
    return pm, json_path, result


def test_scene_has_every_layer(hand_result):
    pm, json_path, result = hand_result
    scene = load_scene(json_path, manager=pm)
    assert set(scene.layers) == set(LAYERS)
    assert all(scene.layers[layer] for layer in LAYERS), {k: len(v) for k, v in scene.layers.items()}
    assert len(scene.layers["hand"]) == 13 + 4  # the DLR hand: 13 collision boxes and 4 rounded fingertips


def test_png_shows_parts_the_chosen_part_and_the_contacts(mug_result, tmp_path):
    pm, json_path, result = mug_result
    assert len(result.parts) >= 2
    png = render_png(load_scene(json_path, manager=pm), tmp_path / "mug.png")
    img = _image(png)
    assert img.shape[0] == 900 and img.shape[1] == 1200 and img.std() > 20  # not blank
    assert _share(img, HIGHLIGHT) > 0.005  # the chosen part
    assert _share(img, (31, 119, 180)) > 0.005  # another part, in its own colour
    assert _share(img, CONTACT) > 0.0002  # contacts


def test_png_without_the_parts_layer_has_no_highlight(mug_result, tmp_path):
    pm, json_path, _ = mug_result
    png = render_png(load_scene(json_path, manager=pm), tmp_path / "mug.png", layers=("contacts",))
    assert _share(_image(png), HIGHLIGHT) < 0.0005


def test_glb_holds_every_layer(hand_result, tmp_path):
    pm, json_path, _ = hand_result
    glb = export_glb(load_scene(json_path, manager=pm), tmp_path / "scene.glb")
    scene = trimesh.load(glb)
    layers = {name.split("/")[0] for name in scene.graph.nodes_geometry}
    assert layers == set(LAYERS)
    assert len(scene.geometry["parts/object"].faces) == hand_result[2].object.face_count


def test_missing_mesh_is_a_clear_error(mug_result, tmp_path):
    import json

    _, json_path, _ = mug_result
    data = json.loads(json_path.read_text())
    data["object"]["source"] = "gone/mug.ply"
    moved = tmp_path / "grasp.json"
    moved.write_text(json.dumps(data))
    with pytest.raises(SceneError, match=r"grasp.json: object mesh 'gone/mug.ply' not found"):
        load_scene(moved)


class _Watch:
    """A local proxy that records every connection: Chromium is pointed at it, so any network
    request the page makes (http, https, websocket) is counted."""

    def __init__(self):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.port = self.sock.getsockname()[1]
        self.requests: list[bytes] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            conn.settimeout(1.0)
            try:
                self.requests.append(conn.recv(200))
            except OSError:
                self.requests.append(b"?")
            conn.close()


def _screenshot(page: Path, shot: Path, fragment: str = "") -> list[bytes]:
    watch = _Watch()
    quiet = [
        "--disable-component-update",
        "--disable-sync",
        "--no-pings",
        "--disable-domain-reliability",
        "--disable-default-apps",
        "--disable-client-side-phishing-detection",
        "--metrics-recording-only",
        "--no-default-browser-check",
        "--disable-features=NetworkTimeServiceQuerying,OptimizationHints,Translate,MediaRouter,DialMediaRouteProvider,AutofillServerCommunication,CertificateTransparencyComponentUpdater",
    ]
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        *quiet,
        f"--proxy-server=127.0.0.1:{watch.port}",
        "--proxy-bypass-list=<-loopback>",
        "--no-first-run",
        f"--user-data-dir={shot.parent / 'profile'}",
        f"--screenshot={shot}",
        "--window-size=900,700",
        "--virtual-time-budget=8000",
        "--run-all-compositor-stages-before-draw",
        page.resolve().as_uri() + fragment,
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert shot.is_file(), proc.stderr[-2000:]
    watch.sock.close()
    return [r for r in watch.requests if not _browser_service(r)]


BROWSER_SERVICES = (
    b"accounts.google.com",
    b"clients2.google.com",
    b"www.google.com",
    b"redirector.gvt1.com",
    b"update.googleapis.com",
    b"optimizationguide-pa.googleapis.com",
    b"safebrowsing.googleapis.com",
)


def _browser_service(request: bytes) -> bool:
    """Chromium's own calls home (sign-in, time, updates), which a page cannot cause or stop."""
    head = request.split(b"\r\n", 1)[0]
    return any(host in head for host in BROWSER_SERVICES)


@pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium (.ci/run installs it)")
def test_the_network_watch_sees_a_page_request(tmp_path):
    page = tmp_path / "leaky.html"
    page.write_text('<!doctype html><img src="http://example.invalid/pixel.png"><p>x</p>')
    requests = _screenshot(page, tmp_path / "leaky.png")
    assert any(b"example.invalid" in r for r in requests)


@pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium (.ci/run installs it)")
def test_viewer_renders_in_headless_chromium_without_network(hand_result, tmp_path):
    pm, json_path, _ = hand_result
    page = write_viewer(load_scene(json_path, manager=pm), tmp_path / "grasp.html")
    text = page.read_text()
    assert "<script src" not in text and "THREE" in text  # three.js is inlined
    requests = _screenshot(page, tmp_path / "shot.png")
    assert requests == [], [r[:90] for r in requests]
    img = _image(tmp_path / "shot.png")
    canvas = img[80:, :]  # below the layer bar
    assert canvas.std() > 10 and _share(canvas, HIGHLIGHT) > 0.003  # WebGL drew the chosen part
    # layers toggle: with the parts hidden, the highlight is gone
    _screenshot(page, tmp_path / "hidden.png", "#hide=parts,primitives")
    assert _share(_image(tmp_path / "hidden.png")[80:, :], HIGHLIGHT) < 0.0005


@pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium (.ci/run installs it)")
def test_ablation_report_with_thumbnails_and_viewers(tmp_path, mug_path, manager):
    from gbc_framework.ablation.report import write_report
    from gbc_framework.ablation.runner import run_ablation
    from gbc_framework.ablation.spec import load_ablation

    data = tmp_path / "objects"
    data.mkdir()
    shutil.copy(mug_path, data / "mug.ply")
    trimesh.creation.box(extents=(0.05, 0.08, 0.1)).export(data / "box.ply")
    spec = tmp_path / "ab.yaml"
    spec.write_text(
        "version: 1\npipeline: {stages: {closure: {plugin: prop1, params: {max_seconds: 0.3}}}}\n"
        "axes: {seg: {stage: segmenter, variants: {curvature: {plugin: curvature}, whole: {plugin: whole}}}}\n"
        f"dataset: {{kind: meshes, path: {data}}}\nseeds: [0]\n"
    )
    run = tmp_path / "run"
    rows = run_ablation(load_ablation(spec, manager), run, workers=1, progress=lambda row: None)
    write_report(rows, run, pictures=True)
    page = run / "report.html"
    text = page.read_text()
    assert text.count('<a href="viewers/') == 4 and len(list((run / "thumbs").glob("*.png"))) == 4
    assert len(list((run / "viewers").glob("*.html"))) == 4
    assert _screenshot(page, tmp_path / "report.png") == []
    assert _image(tmp_path / "report.png").std() > 10
    viewer = next((run / "viewers").glob("curvature*.html"))
    assert _screenshot(viewer, tmp_path / "v.png") == []
    assert _share(_image(tmp_path / "v.png")[80:, :], HIGHLIGHT) > 0.002
