"""Tests of calibkit.tooling.widgets: the pure functions behind the widgets of notebooks 00-02."""

import numpy as np
import pytest

import calibkit as ck
from calibkit import widgets


@pytest.fixture(scope="module")
def cube():
    return ck.calibration_cube()


# -- posed_camera / cube_view (notebook 00) -----------------------------------------------------


def test_posed_camera_defaults_to_the_chapter_camera():
    assert widgets.posed_camera() == ck.chapter_camera()


def test_turning_keeps_the_centre_and_the_intrinsics():
    base = ck.chapter_camera()
    cam = widgets.posed_camera(pan=25.0, pitch=-10.0, roll=40.0)
    np.testing.assert_allclose(cam.position, base.position, atol=1e-9)
    assert (cam.fx, cam.fy, cam.ox, cam.oy) == (base.fx, base.fy, base.ox, base.oy)
    np.testing.assert_allclose(np.linalg.det(cam.R), 1.0)


def test_roll_turns_the_image_about_the_centre(cube):
    base, rolled = ck.chapter_camera(), widgets.posed_camera(roll=90.0)
    d0 = base.project(cube.points) - base.center
    d1 = rolled.project(cube.points) - rolled.center
    # a roll leaves the distance from the optical axis unchanged (in normalised coordinates)
    np.testing.assert_allclose(np.hypot(d0[:, 0] / base.fx, d0[:, 1] / base.fy),
                               np.hypot(d1[:, 0] / base.fx, d1[:, 1] / base.fy))


def test_pan_moves_the_image_sideways(cube):
    base = ck.chapter_camera().project(cube.points)
    panned = widgets.posed_camera(pan=5.0).project(cube.points)
    shift = panned - base
    assert np.all(np.abs(shift[:, 0]) > 50)           # mostly horizontal
    assert np.abs(shift[:, 1]).max() < np.abs(shift[:, 0]).min()


def test_cube_view_in_front(cube):
    view = widgets.cube_view(ck.chapter_camera(), cube)
    assert view.in_front and view.message is None
    np.testing.assert_allclose(view.image_points, ck.chapter_camera().project(cube.points))
    assert view.n_inside == 32
    assert view.summary() == "32 of 32 points in the frame"
    assert view.size == (512.0, 512.0)


@pytest.mark.parametrize("pose", [dict(pan=180.0), dict(distance=700.0), dict(distance=300.0)])
def test_cube_view_behind_returns_a_message_instead_of_raising(cube, pose):
    cam = widgets.posed_camera(**pose)
    with pytest.raises(ValueError):
        cam.project(np.vstack([cube.corners, cube.points]))
    view = widgets.cube_view(cam, cube)
    assert not view.in_front
    assert view.image_points is None and view.n_inside == 0
    assert "behind the camera" in view.message
    assert view.summary().startswith("no image")
    assert view.depths.shape == (32,)


def test_cube_view_counts_points_outside_the_frame(cube):
    view = widgets.cube_view(widgets.posed_camera(pan=60.0), cube)
    assert view.in_front and view.n_inside == 0
    view = widgets.cube_view(widgets.posed_camera(pan=12.0), cube)
    assert 0 < view.n_inside < 32


def test_cube_view_defaults_to_the_cube_and_checks_the_target():
    assert len(widgets.cube_view(ck.chapter_camera()).depths) == 32
    with pytest.raises(ValueError, match="calibkit.Target"):
        widgets.cube_view(ck.chapter_camera(), np.zeros((4, 3)))


# -- perturbed_spectrum (notebook 01) -----------------------------------------------------------


def test_unperturbed_singular_matrix_has_rank_2():
    spec = widgets.perturbed_spectrum(None, "singular")
    assert spec.rank == 2
    assert spec.condition_number > 1e15
    np.testing.assert_array_equal(spec.A, widgets.BASE_MATRICES["singular"])


@pytest.mark.parametrize("log_eps", [-8.0, -5.0, -2.0])
def test_the_smallest_singular_value_follows_the_perturbation(log_eps):
    spec = widgets.perturbed_spectrum(log_eps, "singular", seed=0)
    assert spec.rank == 3
    assert 1e-2 < spec.singular_values[2] / 10**log_eps < 1.0
    np.testing.assert_allclose(spec.condition_number,
                               spec.singular_values[0] / spec.singular_values[2])


def test_well_conditioned_matrix_barely_changes():
    a = widgets.perturbed_spectrum(None, "well-conditioned").singular_values
    b = widgets.perturbed_spectrum(-3.0, "well-conditioned").singular_values
    np.testing.assert_allclose(a, b, atol=2e-3)


def test_perturbed_spectrum_is_reproducible_and_checks_the_name():
    a = widgets.perturbed_spectrum(-4.0, seed=3)
    b = widgets.perturbed_spectrum(-4.0, seed=3)
    np.testing.assert_array_equal(a.A, b.A)
    with pytest.raises(ValueError, match="matrix must be one of"):
        widgets.perturbed_spectrum(-4.0, "random")


# -- direct_spectrum (notebook 02) --------------------------------------------------------------


def test_exact_cube_gives_rank_7():
    spec = widgets.direct_spectrum(32)
    assert spec.rank == 7 and spec.singular_values.shape == (8,)
    assert spec.ratio < 1e-10
    assert spec.note is None and spec.world.shape == (32, 3)


def test_noise_gives_rank_8_with_a_small_last_singular_value():
    spec = widgets.direct_spectrum(32, noise=0.5, seed=1)
    assert spec.rank == 8
    assert 1e-4 < spec.ratio < 0.1


def test_coplanar_points_give_rank_5_and_cap_the_count():
    spec = widgets.direct_spectrum(32, coplanar=True)
    assert spec.rank == 5
    assert len(spec.world) == 16 and np.all(spec.world[:, 0] == 0)
    assert spec.note == "only 16 coplanar points are available; using 16"


def test_coplanar_points_with_image_noise_give_rank_6():
    assert widgets.direct_spectrum(16, coplanar=True, noise=0.5).rank == 6


def test_few_points_pad_the_spectrum_with_zeros():
    spec = widgets.direct_spectrum(5, seed=2)
    assert spec.rank == 5 and spec.singular_values.shape == (8,)
    assert np.all(spec.singular_values[5:] == 0) and spec.condition_number == np.inf


def test_direct_spectrum_matches_calibkit_direct_system():
    spec = widgets.direct_spectrum(12, noise=0.2, seed=4)
    A = ck.direct_system(spec.world, spec.image, ck.chapter_camera().center)
    np.testing.assert_array_equal(spec.A, A)
    np.testing.assert_allclose(spec.singular_values, np.linalg.svd(A, compute_uv=False))


@pytest.mark.parametrize(("kwargs", "message"), [(dict(n_points=0), "n_points"),
                                                 (dict(noise=-1.0), "noise")])
def test_direct_spectrum_rejects_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        widgets.direct_spectrum(**kwargs)


# -- interact: the output as data, never captured ------------------------------------------------


def test_record_outputs_keeps_the_order_of_prints_and_displays():
    """In an IPython shell (a fresh process: the shell is global), prints and displays come
    back as separate outputs in the order they happened; PNG bytes as base64 text."""
    import subprocess
    import sys

    script = (
        "from IPython.core.interactiveshell import InteractiveShell\n"
        "InteractiveShell.instance()\n"
        "from IPython.display import Image, display\n"
        "from calibkit.tooling.widgets import record_outputs\n"
        "png = bytes.fromhex('89504e470d0a1a0a0000000d4948445200000001000000010806000000'\n"
        "                    '1f15c4890000000d49444154789c63f8ffff3f0005fe02fea7d6a4'\n"
        "                    '4f0000000049454e44ae426082')\n"
        "def callback(x):\n"
        "    print('before', x)\n"
        "    display(Image(data=png, format='png'))\n"
        "    print('after')\n"
        "    return 2 * x\n"
        "outputs, result = record_outputs(callback, x=3)\n"
        "print(result, [o['output_type'] for o in outputs], [o.get('text') for o in outputs],\n"
        "      outputs[1]['data']['image/png'][:8])\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == ("6 ['stream', 'display_data', 'stream'] ['before 3\\n', None, "
                           "'after\\n'] iVBORw0K")


def test_record_outputs_without_a_shell_keeps_the_prints():
    outputs, result = widgets.record_outputs(lambda: print("one") or print("two") or 7)
    assert result == 7
    assert outputs == [{"output_type": "stream", "name": "stdout", "text": "one\ntwo\n"}]


def test_record_outputs_turns_an_exception_into_an_error_output():
    def callback():
        print("drawn so far")
        raise ValueError("the cube is behind the camera")

    outputs, result = widgets.record_outputs(callback)
    assert result is None
    assert outputs[0] == {"output_type": "stream", "name": "stdout", "text": "drawn so far\n"}
    error = outputs[-1]
    assert (error["output_type"], error["ename"], error["evalue"]) == (
        "error", "ValueError", "the cube is behind the camera")
    assert error["traceback"][-1] == "ValueError: the cube is behind the camera"


def test_interact_sets_the_output_and_never_captures(monkeypatch):
    """The hang came from ``with out:`` (an Output widget capturing the cell's messages):
    interact must set ``out.outputs`` instead, at the first draw and at every change."""
    import ipywidgets

    entered = []
    monkeypatch.setattr(ipywidgets.Output, "__enter__", lambda self: entered.append(self))

    def callback(n=2, label="a"):
        print(f"{label} * {n}")

    returned = widgets.interact(callback, n=ipywidgets.IntSlider(value=2, min=0, max=9),
                                label=["a", "b"])
    assert returned is callback
    box = callback.widget
    assert isinstance(box, ipywidgets.interactive)
    assert [type(c).__name__ for c in box.children] == ["IntSlider", "Dropdown", "Output"]
    assert box.out.outputs == ({"output_type": "stream", "name": "stdout", "text": "a * 2\n"},)
    box.children[0].value = 5
    box.children[1].value = "b"
    assert box.out.outputs == ({"output_type": "stream", "name": "stdout", "text": "b * 5\n"},)
    assert box.kwargs == {"n": 5, "label": "b"}
    assert entered == [] and box.out.msg_id == ""
