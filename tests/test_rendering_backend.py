import os

import ehgrn


def test_osmesa_is_chosen_where_installed_and_egl_otherwise(monkeypatch, capsys):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.setattr(ehgrn.ctypes.util, "find_library", lambda name: "libOSMesa.so")
    ehgrn._choose_gl_backend()
    assert os.environ["MUJOCO_GL"] == "osmesa"

    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.setattr(ehgrn.ctypes.util, "find_library", lambda name: None)
    monkeypatch.delitem(ehgrn.sys.modules, "mujoco", raising=False)
    ehgrn._choose_gl_backend()
    assert os.environ["MUJOCO_GL"] == "egl"
    note = capsys.readouterr().err.strip().splitlines()
    assert len(note) == 1 and "OSMesa" in note[0] and "EGL" in note[0]


def test_a_chosen_backend_is_left_alone(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "egl")
    ehgrn._choose_gl_backend()
    assert os.environ["MUJOCO_GL"] == "egl"
