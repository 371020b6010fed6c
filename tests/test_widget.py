"""raymarch.web.widget: the explorer as an anywidget widget. The Python side through traits and a
notebook run by nbclient on ipykernel; the front end in Chromium against a stub model."""

from __future__ import annotations

import base64
import io
import json
import textwrap

import numpy as np
import pytest
from raymarch import Camera, Scene
from raymarch.io.metadata import picture_metadata, png_bytes_metadata, read_png_metadata
from raymarch.io.png import encode_png, read_text_chunks

from test_web import IN_CI, launch, wait_ready

try:
    import traitlets
    from raymarch.web.widget import Explorer, Picture, show
except ImportError as error:  # the notebook extra is missing
    if IN_CI:
        raise
    pytest.skip(f"the notebook extra is not installed ({error}): pip install -e '.[notebook]'", allow_module_level=True)

SIZE = (64, 48)


def test_scene_and_camera_are_checked_traits():
    explorer = Explorer(Scene(surface="gyroid", c=0.2), Camera(fov=50.0), size=SIZE, ssaa=1)
    assert explorer.scene["surface"] == "gyroid" and explorer.camera["fov"] == 50.0
    explorer.camera = Camera(eye=(6.0, 5.0, 4.0))
    explorer.scene = {**explorer.scene, "surface": "lame", "p": "inf"}
    scene, camera = explorer.current()
    assert scene.surface == "lame" and scene.p == float("inf") and camera.eye == (6.0, 5.0, 4.0)
    # A partial dict changes the fields it names; the others keep their values.
    explorer.scene = {"p": 3.0}
    explorer.camera = {"fov": 40.0}
    scene, camera = explorer.current()
    assert scene.surface == "lame" and scene.p == 3.0 and camera.eye == (6.0, 5.0, 4.0) and camera.fov == 40.0
    with pytest.raises(traitlets.TraitError, match="--c"):
        explorer.scene = {"c": 99.0}
    with pytest.raises(traitlets.TraitError):
        explorer.camera = "far away"
    assert explorer.current()[0].surface == "lame"
    state = explorer.get_state()
    assert {"scene", "camera", "size", "ssaa", "_config", "_esm", "_css"} <= set(state)
    assert "export default" in state["_esm"] and state["_config"]["model"]["surfaces"]["gyroid"]["prelude"]["bare"]
    explorer.close()


def test_render_draws_the_current_view_headless(renderer):
    explorer = Explorer(Scene(surface="triple-cos", h=1.5), Camera(eye=(7.0, 6.0, 5.0)), size=SIZE, ssaa=1)
    picture = explorer.render()
    assert picture.shape == (48, 64, 3)
    assert np.array_equal(picture, renderer.render(*explorer.current(), SIZE, "color", 1))
    assert explorer.render((32, 24), ssaa=2).shape == (24, 32, 3)
    explorer.close()


def test_show_is_a_picture_with_metadata(tmp_path):
    picture = show(Scene(c=0.5), Camera(eye=(5.0, 6.0, 7.0)), size=(40, 30), ssaa=1)
    assert isinstance(picture, Picture) and picture.size == (40, 30)
    text = read_text_chunks(io.BytesIO(picture._repr_png_()), lambda key: key.startswith("raymarch:"))
    assert json.loads(text["raymarch:scene"])["c"] == 0.5
    scene, camera, _ = read_png_metadata(picture.save(tmp_path / "shown.png"))
    assert scene == Scene(c=0.5) and camera == Camera(eye=(5.0, 6.0, 7.0))
    assert isinstance(show(interactive=True), Explorer)


# -- the front end, in a browser, against a stub of anywidget's model --------------------------------

STUB = """
<!DOCTYPE html><meta charset="utf-8"><div id="el"></div>
<script type="application/json" id="state">@@STATE@@</script>
<script type="application/json" id="esm">@@ESM@@</script>
<script type="module">
class Model {
    constructor(state) { this.state = state; this.handlers = {}; this.saved = []; this.sent = []; }
    send(content, callbacks, buffers) {  // a custom message to the kernel: buffers as base64
        const text = (b) => { let s = ""; for (const x of new Uint8Array(b)) s += String.fromCharCode(x); return btoa(s); };
        this.sent.push({ content, buffers: (buffers || []).map(text) });
    }
    get(key) { return this.state[key]; }
    set(key, value) { this.state[key] = value; }
    on(event, handler) { (this.handlers[event] = this.handlers[event] || []).push(handler); }
    off(event, handler) { this.handlers[event] = (this.handlers[event] || []).filter((h) => h !== handler); }
    save_changes() { this.saved.push(JSON.parse(JSON.stringify({ scene: this.state.scene, camera: this.state.camera }))); }
    emit(key, value) { this.state[key] = value; for (const h of this.handlers[`change:${key}`] || []) h(); }
}
// anywidget imports the widget's _esm from a blob: URL and calls its default export's render().
const code = JSON.parse(document.getElementById("esm").textContent);
const widget = (await import(URL.createObjectURL(new Blob([code], { type: "text/javascript" })))).default;
window.model = new Model(JSON.parse(document.getElementById("state").textContent));
window.el = document.getElementById("el");
window.cleanup = widget.render({ model: window.model, el: window.el });
</script>
"""


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    manager, context = launch(tmp_path_factory)
    yield context
    context.close()
    manager.stop()


def test_the_front_end_syncs_the_model_both_ways(browser, tmp_path):
    explorer = Explorer(Scene(), Camera(), size=SIZE, ssaa=1)
    state = {key: explorer.get_state()[key] for key in ("_config", "scene", "camera", "size", "ssaa")}
    escape = lambda value: json.dumps(value).replace("<", "\\u003c")  # noqa: E731
    path = tmp_path / "stub.html"
    esm = explorer.get_state()["_esm"]
    path.write_text(STUB.replace("@@ESM@@", escape(esm)).replace("@@STATE@@", escape(state)), encoding="utf-8")
    page = browser.new_page()
    problems = []
    page.on("pageerror", lambda error: problems.append(str(error)))
    page.on("console", lambda message: problems.append(message.text) if message.type == "error" else None)
    page.goto(path.as_uri())
    page.wait_for_function("Boolean(window.cleanup)", timeout=60_000)
    assert not problems, problems
    wait_ready(page)
    # Once the view settles the front end sends its frame, with raymarch's metadata, for the output.
    page.wait_for_function("window.model.sent.length > 0")
    first = page.evaluate("window.model.sent[0]")
    assert first["content"] == {"type": "picture"}
    scene, camera, render = png_bytes_metadata(base64.b64decode(first["buffers"][0]))
    assert scene == Scene() and camera == Camera() and render["size"] == list(SIZE) and render["renderer"].startswith("WebGL2")
    # The view to the model: a drag changes the camera, and the model is saved.
    box = page.locator("#el canvas").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 20, y, steps=3)
    page.mouse.up()
    page.wait_for_function("window.model.saved.length > 0")
    wait_ready(page)
    page.wait_for_timeout(300)  # the last moves' save, sent 100 ms after them
    saved = page.evaluate("window.model.saved.at(-1)")
    assert Camera.from_dict(saved["camera"]) != Camera() and Scene.from_dict(saved["scene"]) == Scene()
    assert Camera.from_dict(saved["camera"]) == Camera.from_dict(page.evaluate("window.el.raymarch.state().camera"))
    # ... and the moved view's picture, which the kernel keeps as the output's picture of the view.
    page.wait_for_function("window.model.sent.length > 1")
    png = base64.b64decode(page.evaluate("window.model.sent.at(-1).buffers[0]"))
    assert png_bytes_metadata(png)[1] == Camera.from_dict(saved["camera"])
    explorer.camera = saved["camera"]
    explorer._front_message(explorer, {"type": "picture"}, [memoryview(png)])
    bundle, _ = explorer._repr_mimebundle_()
    assert base64.b64decode(bundle["image/png"]) == png and "application/vnd.jupyter.widget-view+json" in bundle
    explorer._front_message(explorer, {"type": "picture"}, [b"not a png"])  # refused: the picture stays
    assert base64.b64decode(explorer._repr_mimebundle_()[0]["image/png"]) == png
    # What Python validates, the front end takes: the model to the view.
    explorer.scene = Scene(surface="gyroid", c=0.3)
    explorer.camera = Camera(eye=(5.0, 5.0, 5.0))
    count = page.evaluate("window.model.saved.length")
    page.evaluate("([scene, camera]) => { window.model.emit('scene', scene); window.model.emit('camera', camera); }",
                  [explorer.scene, explorer.camera])
    wait_ready(page)
    shown = page.evaluate("window.el.raymarch.state()")
    assert not problems, problems
    assert Scene.from_dict(shown["scene"]) == Scene(surface="gyroid", c=0.3)
    assert Camera.from_dict(shown["camera"]) == Camera(eye=(5.0, 5.0, 5.0))
    page.wait_for_timeout(250)
    assert page.evaluate("window.model.saved.length") == count, "a change from the model is not sent back"
    page.evaluate("window.cleanup()")
    assert page.evaluate("window.el.querySelector('canvas')") is None
    assert not problems, problems
    page.close()
    explorer.close()


# -- the kernel side, in a notebook run by nbclient ------------------------------------------------

def test_a_notebook_syncs_the_traits_through_the_comm():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    cells = [
        """
        from raymarch import Camera, Scene
        from raymarch.web.widget import Explorer
        explorer = Explorer(Scene(surface="gyroid"), Camera(), size=(64, 48), ssaa=1)
        print(explorer.model_id)
        explorer
        """,
        """
        print(explorer.camera["eye"], explorer.current()[1].fov)
        explorer.scene = Scene(surface="lame", p=3.0)
        print(explorer.render((16, 12)).shape)
        """,
    ]
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(textwrap.dedent(c).strip()) for c in cells])
    client = nbclient.NotebookClient(notebook, timeout=120, kernel_name="python3", store_widget_state=True)
    with client.setup_kernel():
        client.execute_cell(notebook.cells[0], 0)
        outputs = notebook.cells[0].outputs
        model_id = next(o["text"] for o in outputs if o.get("name") == "stdout").strip()
        assert any("application/vnd.jupyter.widget-view+json" in o.get("data", {}) for o in outputs)
        # What a front end sends when the view moves: an update of the camera trait.
        camera = Camera(eye=(4.0, 3.0, 2.0), fov=60.0).to_dict()
        message = client.kc.session.msg("comm_msg", {"comm_id": model_id, "data": {
            "method": "update", "state": {"camera": json.loads(json.dumps(camera))}, "buffer_paths": []}})
        client.kc.shell_channel.send(message)
        client.execute_cell(notebook.cells[1], 1)
        text = "".join(o.get("text", "") for o in notebook.cells[1].outputs)
        assert "[4.0, 3.0, 2.0] 60.0" in text and "(12, 16, 3)" in text, notebook.cells[1].outputs
        client.set_widgets_metadata()
    states = notebook.metadata["widgets"]["application/vnd.jupyter.widget-state+json"]["state"]
    kept = states[model_id]["state"]  # what the kernel sent the front end: the new scene
    assert kept["scene"]["surface"] == "lame" and kept["scene"]["p"] == 3.0


def run_cell(client, notebook, index):
    client.execute_cell(notebook.cells[index], index)
    return notebook.cells[index].outputs


def output_picture(outputs):
    """The image/png beside the widget view in a cell's outputs: its bytes, pixels and metadata."""
    data = next(o["data"] for o in outputs if "application/vnd.jupyter.widget-view+json" in o.get("data", {}))
    png = base64.b64decode(data["image/png"])
    from PIL import Image

    return png, np.asarray(Image.open(io.BytesIO(png))), png_bytes_metadata(png)


def test_a_notebook_output_carries_a_picture_of_the_view(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    from nbclient.util import run_sync

    cells = [
        """
        from raymarch import Camera, Scene
        from raymarch.web.widget import Explorer
        explorer = Explorer(Scene(surface="gyroid", c=0.2), Camera(eye=(5.0, 4.0, 3.0)), size=(64, 48), ssaa=1)
        print(explorer.model_id)
        explorer
        """,
        """
        explorer.camera = Camera(eye=(6.0, -6.0, 6.0))
        explorer.update_picture()
        """,
    ]
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(textwrap.dedent(c).strip()) for c in cells])
    client = nbclient.NotebookClient(notebook, timeout=120, kernel_name="python3", store_widget_state=True)
    with client.setup_kernel():
        outputs = run_cell(client, notebook, 0)
        model_id = next(o["text"] for o in outputs if o.get("name") == "stdout").strip()
        # Drawn headless by the kernel when shown: a PNG with the metadata raymarch render writes.
        _, pixels, (scene, camera, render) = output_picture(outputs)
        assert pixels.shape == (48, 64, 3) and pixels.std() > 10
        assert scene == Scene(surface="gyroid", c=0.2) and camera == Camera(eye=(5.0, 4.0, 3.0)) and render["size"] == [64, 48]
        # The front end's picture of its settled view (a custom comm message with the PNG as a buffer)
        # replaces it in every output of the widget.
        moved = Camera(eye=(4.0, 5.0, 3.0))
        sent = encode_png(np.full((48, 64, 3), 77, np.uint8),
                          picture_metadata((64, 48), scene, moved, ssaa=1, renderer_name="WebGL2 test"))
        message = client.kc.session.msg("comm_msg", {"comm_id": model_id, "data": {"method": "custom", "content": {"type": "picture"}}})
        message["buffers"] = [sent]
        client.kc.shell_channel.send(message)
        for _ in range(200):
            update = run_sync(client.kc.get_iopub_msg)(timeout=30)  # the client is asynchronous
            if update["msg_type"] == "update_display_data":
                break
        assert base64.b64decode(update["content"]["data"]["image/png"]) == sent
        assert "application/vnd.jupyter.widget-view+json" in update["content"]["data"]
        # Without a front end, update_picture() draws the view again, into the first cell's output.
        run_cell(client, notebook, 1)
        client.set_widgets_metadata()
    path = tmp_path / "saved.ipynb"
    nbformat.write(notebook, path)
    _, pixels, (scene, camera, _) = output_picture(nbformat.read(path, as_version=4).cells[0].outputs)
    assert camera == Camera(eye=(6.0, -6.0, 6.0)) and scene.surface == "gyroid" and pixels.std() > 10


def test_a_scene_or_camera_at_the_end_of_a_cell_shows_its_picture():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    cells = ["import raymarch\nraymarch.Scene(surface='gyroid')", "raymarch.Camera(eye=(5.0, 4.0, 3.0))"]
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in cells])
    nbclient.NotebookClient(notebook, timeout=120, kernel_name="python3").execute()
    from PIL import Image

    for cell in notebook.cells:
        data = next(o["data"] for o in cell.outputs if o.get("output_type") == "execute_result")
        png = base64.b64decode(data["image/png"])
        picture = Image.open(io.BytesIO(png))
        assert picture.size == (320, 240) and np.asarray(picture).std() > 10
        assert png_bytes_metadata(png)[2]["size"] == [320, 240]  # the metadata raymarch render writes
    assert png_bytes_metadata(base64.b64decode(notebook.cells[0].outputs[0]["data"]["image/png"]))[0] == Scene(surface="gyroid")
    assert png_bytes_metadata(base64.b64decode(notebook.cells[1].outputs[0]["data"]["image/png"]))[1] == Camera(eye=(5.0, 4.0, 3.0))


def test_record_gives_animates_frames_with_their_metadata(renderer):
    from PIL import Image
    from raymarch.model.animation import Animation, Sweep

    explorer = Explorer(Scene(), Camera(eye=(7.0, -5.5, 4.0)), size=(48, 36), ssaa=1)
    pngs = explorer.record("c", -0.5, 0.5, 3)
    assert len(pngs) == 3
    animation = Animation(*explorer.current(), 3, (Sweep("c", -0.5, 0.5),))
    for k, png in enumerate(pngs):
        scene, camera, render = png_bytes_metadata(png, "frame")
        assert scene == animation.frame(k).scene and scene.c == (-0.5, 0.0, 0.5)[k] and camera == explorer.current()[1]
        assert render["frame"] == k and render["frames"] == 3 and render["animation"]["frame"] == k
        assert render["size"] == [48, 36] and render["ssaa"] == 1 and render["fps"] == 25.0
        pixels = np.asarray(Image.open(io.BytesIO(png)))
        assert np.array_equal(pixels, renderer.render(scene, camera, (48, 36), "color", 1))
    assert explorer.current()[0].c == Scene().c  # the view is not changed
    with pytest.raises(ValueError, match="^param: "):
        explorer.record("h", 0.0, 1.0, 2)  # schwarz does not read h
    with pytest.raises(ValueError, match="^param: "):
        explorer.record("section", 0.0, 1.0, 2)
    with pytest.raises(ValueError, match="frames"):
        explorer.record("c", 0.0, 1.0, 0)
    explorer.close()
