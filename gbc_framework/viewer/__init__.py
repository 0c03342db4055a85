"""A self-contained HTML viewer of a :class:`~gbc_framework.scene.Scene`: three.js (r147, MIT, shipped
in this folder) and the scene's geometry are inlined, so the file opens offline and makes no network
request. Orbit with the left mouse button, pan with the right one, zoom with the wheel; one checkbox
per layer (parts, primitives, contacts, hand, path); ``grasp.html#hide=parts,hand`` opens with
those layers off."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np

from ..destinations import atomic_write_text
from ..scene import LAYERS, Scene, SceneLines, SceneMesh

HERE = Path(__file__).parent
MAX_FACES = 60000


def _b64(array: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(array).tobytes()).decode("ascii")


def scene_payload(scene: Scene, max_faces: int = MAX_FACES) -> dict:
    """The scene as JSON-ready data: per layer, meshes (unshared vertices with per-vertex colours) and lines."""
    layers = {}
    for layer in LAYERS:
        items = []
        for item in scene.layers[layer]:
            if isinstance(item, SceneMesh):
                faces = np.arange(len(item.mesh.faces))
                if len(faces) > max_faces:  # keep the file light: an area-weighted subset
                    rng = np.random.default_rng(0)
                    p = item.mesh.area_faces / item.mesh.area_faces.sum()
                    faces = np.unique(rng.choice(len(faces), size=max_faces, replace=False, p=p))
                tri = item.mesh.triangles[faces].astype(np.float32).reshape(-1, 3)
                col = np.repeat(item.face_colors[faces], 3, axis=0).astype(np.uint8)
                items.append(
                    {
                        "kind": "mesh",
                        "name": item.name,
                        "positions": _b64(tri),
                        "colors": _b64(col),
                        "opacity": float(item.opacity),
                        "wire": bool(item.wire),
                    }
                )
            elif isinstance(item, SceneLines):
                items.append(
                    {
                        "kind": "lines",
                        "name": item.name,
                        "positions": _b64(item.segments.astype(np.float32).reshape(-1, 3)),
                        "color": list(item.color),
                    }
                )
        layers[layer] = items
    lo, hi = scene.bounds()
    return {"title": scene.title, "layers": layers, "bounds": [lo.tolist(), hi.tolist()], "notes": scene.notes}


_SCRIPT = r"""
const data = JSON.parse(document.getElementById('scene-data').textContent);
function decode(b64, Type) { const s = atob(b64); const u = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i); return new Type(u.buffer); }
const canvas = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({canvas, antialias: true, preserveDrawingBuffer: true});
renderer.setPixelRatio(window.devicePixelRatio || 1);
const scene = new THREE.Scene(); scene.background = new THREE.Color(0xf4f4f4);
scene.add(new THREE.AmbientLight(0xffffff, 0.55));
const sun = new THREE.DirectionalLight(0xffffff, 0.6); scene.add(sun);
const lo = new THREE.Vector3(...data.bounds[0]), hi = new THREE.Vector3(...data.bounds[1]);
const centre = lo.clone().add(hi).multiplyScalar(0.5); const radius = Math.max(hi.distanceTo(lo) / 2, 1e-6);
const camera = new THREE.PerspectiveCamera(40, 1, radius / 100, radius * 100);
const groups = {};
for (const [layer, items] of Object.entries(data.layers)) {
  const g = new THREE.Group(); g.name = layer; groups[layer] = g; scene.add(g);
  for (const it of items) {
    const geo = new THREE.BufferGeometry();
    geo.setAttribute('position', new THREE.BufferAttribute(decode(it.positions, Float32Array), 3));
    if (it.kind === 'mesh') {
      geo.setAttribute('color', new THREE.BufferAttribute(decode(it.colors, Uint8Array), 3, true));
      geo.computeVertexNormals();
      const mat = new THREE.MeshLambertMaterial({vertexColors: true, transparent: it.opacity < 1,
                                                 opacity: it.opacity,
                                                 side: THREE.DoubleSide, wireframe: it.wire,
                                                 depthWrite: it.opacity >= 1});
      g.add(new THREE.Mesh(geo, mat));
    } else {
      const c = new THREE.Color(it.color[0] / 255, it.color[1] / 255, it.color[2] / 255);
      g.add(new THREE.LineSegments(geo, new THREE.LineBasicMaterial({color: c})));
    }
  }
}
// orbit controls of our own: left drag rotates, right drag pans, wheel zooms
let theta = -0.9, phi = 1.1, dist = radius * 3.2; const target = centre.clone();
function place() {
  camera.position.set(target.x + dist * Math.sin(phi) * Math.cos(theta),
                      target.y + dist * Math.sin(phi) * Math.sin(theta),
                      target.z + dist * Math.cos(phi));
  camera.up.set(0, 0, 1); camera.lookAt(target); sun.position.copy(camera.position); draw(); }
function draw() { renderer.render(scene, camera); }
function resize() { const w = canvas.clientWidth, h = canvas.clientHeight; renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1); camera.updateProjectionMatrix(); draw(); }
let drag = null;
canvas.addEventListener('contextmenu', e => e.preventDefault());
canvas.addEventListener('pointerdown', e => { drag = {x: e.clientX, y: e.clientY, b: e.button}; });
window.addEventListener('pointerup', () => { drag = null; });
window.addEventListener('pointermove', e => { if (!drag) return; const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  drag.x = e.clientX; drag.y = e.clientY;
  if (drag.b === 0) { theta -= dx * 0.01; phi = Math.min(Math.max(phi - dy * 0.01, 0.05), Math.PI - 0.05); }
  else { const right = new THREE.Vector3().subVectors(camera.position, target).cross(camera.up).normalize();
         target.addScaledVector(right, dx * dist * 0.002); target.z += dy * dist * 0.002; }
  place(); });
canvas.addEventListener('wheel', e => {
  e.preventDefault(); dist *= Math.exp(e.deltaY * 0.001); place(); }, {passive: false});
for (const box of document.querySelectorAll('input[data-layer]')) {
  box.addEventListener('change', () => { groups[box.dataset.layer].visible = box.checked; draw(); }); }
// grasp.html#hide=parts,hand opens with those layers off (handy for links and tests)
const hidden = (new URLSearchParams(location.hash.slice(1)).get('hide') || '').split(',');
for (const box of document.querySelectorAll('input[data-layer]')) {
  if (hidden.includes(box.dataset.layer)) { box.checked = false; groups[box.dataset.layer].visible = false; } }
window.addEventListener('resize', resize);
resize(); place();
window.gbcViewer = {groups, draw, camera};
document.body.dataset.ready = 'yes';
"""


def viewer_html(scene: Scene) -> str:
    """The complete HTML page (three.js and the scene inlined)."""
    payload = json.dumps(scene_payload(scene)).replace("</", "<\\/")
    three = (HERE / "three.min.js").read_text()
    counts = {layer: len(scene.layers[layer]) for layer in LAYERS}
    boxes = "".join(
        f'<label><input type="checkbox" data-layer="{layer}" {"checked" if counts[layer] else "disabled"}> {layer} '
        f"({counts[layer]})</label>"
        for layer in LAYERS
    )
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in scene.notes)
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(scene.title)}</title>
<meta http-equiv="Content-Security-Policy"
      content="default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:">
<style>html,body{{margin:0;height:100%;font:14px sans-serif}}
#bar{{position:absolute;top:0;left:0;right:0;padding:6px 10px;background:#fffc}}
#bar label{{margin-right:14px}} #view{{width:100%;height:100%;display:block}}</style></head>
<body><div id="bar"><b>{html.escape(scene.title)}</b><br>{boxes}<ul>{notes}</ul></div><canvas id="view"></canvas>
<script id="scene-data" type="application/json">{payload}</script>
<script>{three}</script>
<script>{_SCRIPT}</script></body></html>
"""


def write_viewer(scene: Scene, path: str | Path) -> Path:
    return atomic_write_text(path, viewer_html(scene))
