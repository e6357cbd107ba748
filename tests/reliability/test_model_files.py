"""Files MuJoCo would open itself: slipmj reads every file a model is compiled from under
its own input rules and hands MuJoCo the bytes (slipmj.gripper.model_files), bounds the
model before MuJoCo parses it, and turns MuJoCo's warnings into its own lines.

Each hostile input ends in one line naming the file, exit status 2, within its time
limit; cases that once hung run in a child process with a timeout."""

from __future__ import annotations

import os
import shutil
import struct
import time
import zlib
from pathlib import Path

import pytest

from slipmj.errors import ModelError
from slipmj.gripper import model_files
from slipmj.gripper import scene as sc
from tests.helpers import run_slipmj

BAR = Path(str(sc.MODELS)) / "gripper"
EMPTY_WORLD = '<worldbody><geom size=".1"/></worldbody>'


@pytest.fixture
def user_scene(tmp_path) -> Path:
    """The bar scene as a user's: scene.yaml and scene.xml, the gripper in sub/."""
    (tmp_path / "sub").mkdir()
    shutil.copy(BAR / "gripper.xml", tmp_path / "sub" / "gripper.xml")
    xml = (BAR / "scene.xml").read_text().replace('file="gripper.xml"', 'file="sub/gripper.xml"')
    (tmp_path / "scene.xml").write_text(xml)
    text = (BAR / "scene.yaml").read_text().replace("name: bar", "name: mybar")
    (tmp_path / "scene.yaml").write_text(text)
    return tmp_path / "scene.yaml"


def one_error_line(done, *words) -> str:
    assert done.returncode == 2, (done.returncode, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("slipmj simulate: error: "), done.stderr
    for w in words:
        assert w in lines[0], lines[0]
    assert "unexpected" not in lines[0] and "Traceback" not in done.stderr
    return lines[0]


def _png(width: int, height: int) -> bytes:
    """A grey 8-bit PNG, written with zlib (no image library needed)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    rows = b"".join(b"\0" + b"\x80" * width for _ in range(height))
    head = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", head)
        + chunk(b"IDAT", zlib.compress(rows))
        + chunk(b"IEND", b"")
    )


def simulate(scene, *extra, timeout=60):
    return run_slipmj(
        "simulate", "--backend", "mujoco", "--scene", scene, "--duration", "0.02", *extra,
        timeout=timeout,
    )  # fmt: skip


def test_what_is_read_is_every_file_the_model_names(tmp_path):
    """Includes (beside the includer or the main file, nested), meshes and height fields
    under meshdir, textures under texturedir, a comment holding "--" (MuJoCo accepts it,
    Python's XML parsers do not): all read, and the model compiles from those bytes
    alone after every file on disk is gone."""
    (tmp_path / "meshes").mkdir()
    (tmp_path / "tex").mkdir()
    (tmp_path / "inc" / "deeper").mkdir(parents=True)
    (tmp_path / "meshes" / "box.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    png = _png(4, 4)
    (tmp_path / "tex" / "t.png").write_bytes(png)
    (tmp_path / "meshes" / "h.png").write_bytes(png)
    (tmp_path / "inc" / "a.xml").write_text('<mujoco><include file="deeper/b.xml"/></mujoco>')
    (tmp_path / "inc" / "deeper" / "b.xml").write_text(
        '<mujoco><worldbody><geom type="mesh" mesh="box"/></worldbody></mujoco>'
    )
    (tmp_path / "main.xml").write_text(
        """<mujoco>
  <!-- a comment with -- inside, which MuJoCo accepts -->
  <compiler meshdir="meshes" texturedir="tex"/>
  <asset>
    <mesh name="box" file="box.obj"/>
    <texture name="t" type="2d" file="t.png"/>
    <hfield name="h" file="h.png" size="1 1 0.1 0.1"/>
  </asset>
  <include file="inc/a.xml"/>
  <worldbody><geom type="hfield" hfield="h"/></worldbody>
</mujoco>"""
    )
    files = model_files.read(tmp_path / "main.xml")
    assert set(files.names) == {
        "main.xml", "inc/a.xml", "inc/deeper/b.xml", "meshes/box.obj", "tex/t.png",
        "meshes/h.png",
    }  # fmt: skip
    for p in sorted(tmp_path.rglob("*"), reverse=True):
        p.rmdir() if p.is_dir() else p.unlink()
    model = model_files.compile_spec(files.spec())
    assert (model.nmesh, model.ntex, model.nhfield) == (1, 1, 1)


@pytest.mark.parametrize("how", ["absolute", "dotdot"])
def test_a_file_outside_the_folder_is_read_by_slipmj_too(tmp_path, how):
    """An include named by an absolute path or through '..': read by slipmj, so after
    the file is replaced by a FIFO MuJoCo still compiles (it never opens it)."""
    outside = tmp_path / "shared.xml"
    outside.write_text(f"<mujoco>{EMPTY_WORLD}</mujoco>")
    (tmp_path / "model").mkdir()
    name = str(outside) if how == "absolute" else "../shared.xml"
    main = tmp_path / "model" / "main.xml"
    main.write_text(f'<mujoco><include file="{name}"/></mujoco>')
    files = model_files.read(main)
    outside.unlink()
    os.mkfifo(outside)
    assert model_files.compile_spec(files.spec()).ngeom == 1


def test_a_fifo_include_and_a_fifo_model_are_refused_at_once(user_scene):
    sub = user_scene.parent / "sub" / "gripper.xml"
    sub.unlink()
    os.mkfifo(sub)
    t0 = time.monotonic()
    line = one_error_line(simulate(user_scene), "scene.yaml: model:", "gripper.xml", "FIFO")
    assert "line 5" in line
    (user_scene.parent / "scene.xml").unlink()
    os.mkfifo(user_scene.parent / "scene.xml")
    one_error_line(simulate(user_scene), "scene.xml: a FIFO (named pipe)")
    assert time.monotonic() - t0 < 60


def test_a_huge_sparse_include_is_refused_by_its_size(user_scene):
    sub = user_scene.parent / "sub" / "gripper.xml"
    with open(sub, "r+b") as f:
        f.truncate(2 << 30)  # 2 GiB, sparse
    one_error_line(simulate(user_scene), "2,147,483,648 bytes", "at most from an MJCF file")


def test_a_resource_name_with_a_scheme_is_refused(tmp_path):
    main = tmp_path / "m.xml"
    main.write_text("<mujoco><asset><mesh name='m' file='package://x/m.stl'/></asset></mujoco>")
    with pytest.raises(ModelError, match="line 1: mesh file 'package://x/m.stl': a resource"):
        model_files.read(main)


def test_replicate_is_counted_before_mujoco_parses(tmp_path):
    """300 bytes that would make MuJoCo's parser run for hours: refused at once; nested
    counts multiply."""
    main = tmp_path / "m.xml"
    for body, want in [
        ('<replicate count="10000000" offset=".1 0 0"><body><geom size=".01"/></body>'
         "</replicate>", "19,999,998"),
        ('<replicate count="100"><replicate count="100"><geom size=".01"/></replicate>'
         "</replicate>", "10,098"),
    ]:  # fmt: skip
        main.write_text(f"<mujoco><worldbody>{body}</worldbody></mujoco>")
        t0 = time.monotonic()
        with pytest.raises(ModelError, match=f"<replicate> would create {want} elements"):
            model_files.read(main)
        assert time.monotonic() - t0 < 1.0
    main.write_text(
        '<mujoco><worldbody><replicate count="10" offset=".1 0 0"><body><geom size=".01"/>'
        "</body></replicate></worldbody></mujoco>"
    )
    files = model_files.read(main)
    model_files.vet(files)
    assert model_files.compile_spec(files.spec()).nbody == 11


@pytest.mark.parametrize(
    "asset",
    [
        "<hfield name='h' nrow='20000' ncol='20000' size='1 1 1 1'/>",  # 1.6 GB of floats
        "<texture name='t' type='2d' builtin='checker' width='20000' height='20000'/>",
    ],
)
def test_a_model_too_large_to_compile_is_refused_within_the_vetting_limits(tmp_path, asset):
    """Small files that compile to gigabytes: the bounded first compile in a child process
    refuses them (out of its memory), and this process never starts them."""
    main = tmp_path / "m.xml"
    main.write_text(f"<mujoco><asset>{asset}</asset>{EMPTY_WORLD}</mujoco>")
    files = model_files.read(main)
    t0 = time.monotonic()
    with pytest.raises(ModelError, match="m.xml: cannot (load|compile) the MuJoCo model"):
        model_files.vet(files)
    assert time.monotonic() - t0 < model_files.VET_SECONDS


def test_the_vetting_child_is_stopped_at_its_time_limit(tmp_path, monkeypatch):
    monkeypatch.setattr(model_files, "VET_SECONDS", 0.3)
    main = tmp_path / "m.xml"  # a flex grid MuJoCo takes seconds to build
    main.write_text(
        "<mujoco><worldbody><flexcomp name='f' type='grid' count='60 60 60' "
        "spacing='.1 .1 .1' dim='3'/></worldbody></mujoco>"
    )
    t0 = time.monotonic()
    with pytest.raises(ModelError, match="did not parse and compile the model within 0.3 s"):
        model_files.vet(model_files.read(main))
    assert time.monotonic() - t0 < 5


def test_mujoco_s_warnings_are_slipmj_s_lines_and_no_log_file_is_written(user_scene):
    """A NaN in the scene's MJCF: MuJoCo warns; slipmj says it in one warning line (not
    MuJoCo's raw WARNING and blank line) and MUJOCO_LOG.TXT appears nowhere."""
    xml = user_scene.parent / "scene.xml"
    xml.write_text(xml.read_text().replace('rgba="0.85 0.6 0.3 1"', 'rgba="nan 0.6 0.3 1"', 1))
    done = run_slipmj(
        "simulate", "--backend", "mujoco", "--scene", "scene.yaml", "--duration", "0.02",
        "--json", cwd=user_scene.parent,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip().splitlines() == [
        "slipmj simulate: warning: MuJoCo: XML contains a 'NaN'. Please check it carefully."
    ], done.stderr
    assert not list(user_scene.parent.rglob("MUJOCO_LOG.TXT"))


def test_a_zero_timestep_is_refused_in_one_line(user_scene):
    xml = user_scene.parent / "scene.xml"
    xml.write_text(xml.read_text().replace('timestep="1e-3"', 'timestep="0"'))
    one_error_line(simulate(user_scene), "scene.xml: option timestep 0: expected a number > 0 s")


def test_a_centre_of_mass_far_outside_the_object_is_refused_in_one_line():
    done = simulate("patch", "--com-offset", "1e6")
    one_error_line(done, "com_offset: 1e+06 m puts the centre of mass outside the object")
