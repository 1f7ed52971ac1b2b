"""Every plot function returns a ControlPlot, colours per controller, gains apart by unit."""

import matplotlib

matplotlib.use("Agg")

import control  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import mrcontrol  # noqa: E402
from mrcontrol.analysis.plotting import _OTHER_COLORS, controller_styles  # noqa: E402

SHORT_STEP = mrcontrol.step(0.05, 0.05)


@pytest.fixture(scope="module")
def result():
    return mrcontrol.compare(["skyhook", "groundhook"], SHORT_STEP, 0.3)


@pytest.fixture(scope="module")
def measured():
    """Two 'measured' gains (the linear car at 9 frequencies): no simulation."""
    omega = 2 * np.pi * np.geomspace(0.5, 20.0, 9)
    frd = mrcontrol.transmissibility(outputs=["x_p", "a_p"], omega=omega)
    return {"skyhook": frd, "fuzzy 5 mm": frd}


def _check(cplt, shape=None):
    assert isinstance(cplt, control.ControlPlot)
    assert isinstance(cplt.lines, np.ndarray) and cplt.lines.dtype == object
    assert isinstance(cplt.axes, np.ndarray) and cplt.axes.dtype == object
    assert cplt.lines.shape == cplt.axes.shape
    if shape is not None:
        assert cplt.axes.shape == shape
    assert all(ax.figure is cplt.figure for ax in cplt.axes.flat)
    return cplt


def _colors(cplt):
    """``{legend label: colour}`` of the lines of a figure."""
    out = {}
    for artists in cplt.lines.flat:
        for artist in artists:
            label = artist.get_label()
            if not label.startswith("_"):
                out.setdefault(label, matplotlib.colors.to_hex(artist.get_color()))
    return out


def test_controller_color_is_stable_and_covers_the_registry():
    colors = {name: mrcontrol.analysis.controller_color(name) for name in mrcontrol.CONTROLLERS}
    assert len(set(colors.values())) == len(colors)            # one colour each
    assert mrcontrol.analysis.controller_color("skyhook") == "#2ca02c"
    assert mrcontrol.analysis.controller_color("fuzzy 5 mm") == colors["fuzzy"]
    assert mrcontrol.analysis.controller_color("skyhook_on_off") == colors["skyhook_on_off"]
    other = mrcontrol.analysis.controller_color("my design")           # crc32: the same everywhere
    assert other == mrcontrol.analysis.controller_color("my design") and other in _OTHER_COLORS
    assert other not in colors.values()
    with pytest.raises(TypeError, match="name"):
        mrcontrol.analysis.controller_color(3)


def test_one_figure_tells_unknown_names_apart():
    names = [f"design {k}" for k in range(len(_OTHER_COLORS))]
    styles = controller_styles(names)
    assert len({s["color"] for s in styles.values()}) == len(names)
    both = controller_styles(["fuzzy 5 mm", "fuzzy 25 mm"])           # one controller, two styles
    assert both["fuzzy 5 mm"]["color"] == both["fuzzy 25 mm"]["color"]
    assert both["fuzzy 5 mm"]["linestyle"] != both["fuzzy 25 mm"]["linestyle"]


def test_every_plot_function_returns_a_control_plot(result, measured):
    fis = mrcontrol.paper.paper_fuzzy_system()
    _check(mrcontrol.plot_responses(result.responses), (3, 1))
    _check(mrcontrol.studies.plot_comparison(result, ("a_p", "x_p")), (2, 1))
    _check(mrcontrol.studies.plot_improvements(result), (1, 1))
    _check(mrcontrol.plot_transmissibility(), (1, 2))
    _check(mrcontrol.analysis.plot_loop_transmissibility(measured), (1, 2))
    _check(mrcontrol.damper.plot_hysteresis(mrcontrol.ChoiPolynomialDamper(),
                                            currents=(0.0, 1.0), points_per_cycle=100), (1, 2))
    _check(mrcontrol.fuzzy.plot_membership(fis.inputs[0]), (1, 1))
    _check(mrcontrol.fuzzy.plot_surface(fis, kind="contour", n=11), (1, 1))
    _check(mrcontrol.fuzzy.plot_rule_table(fis), (1, 1))


def test_one_axes_functions_draw_in_the_given_axes(result):
    fig, ax = plt.subplots()
    fis = mrcontrol.paper.paper_fuzzy_system()
    for cplt in (mrcontrol.studies.plot_improvements(result, ax=ax),
                 mrcontrol.fuzzy.plot_membership(fis.inputs[0], ax=ax),
                 mrcontrol.fuzzy.plot_rule_table(fis, ax=ax),
                 mrcontrol.plot_transmissibility(mrcontrol.transmissibility(outputs=["x_p"]),
                                                 ax=ax)):
        assert cplt.axes[0, 0] is ax and cplt.figure is fig
    with pytest.raises(ValueError, match="ax must hold 2 axes"):
        mrcontrol.plot_transmissibility(ax=ax)                # x_p ... and a_p: two units
    with pytest.raises(TypeError, match="ax"):
        mrcontrol.fuzzy.plot_membership(fis.inputs[0], ax="left")


def test_a_controller_has_the_same_colour_in_every_figure(result, measured):
    responses = _colors(mrcontrol.studies.plot_comparison(result))
    bars = {c.get_label(): matplotlib.colors.to_hex(c.patches[0].get_facecolor())
            for c in mrcontrol.studies.plot_improvements(result).lines[0, 0]}
    gains = _colors(mrcontrol.analysis.plot_loop_transmissibility(measured))
    expected = mrcontrol.analysis.controller_color("skyhook")
    assert responses["skyhook"] == bars["skyhook"] == gains["skyhook"] == expected
    assert responses["groundhook"] == bars["groundhook"] == \
        mrcontrol.analysis.controller_color("groundhook")
    assert gains["fuzzy 5 mm"] == mrcontrol.analysis.controller_color("fuzzy")
    assert responses["passive"] == mrcontrol.analysis.controller_color("passive")


def test_transmissibility_puts_each_unit_on_its_own_axes():
    cplt = mrcontrol.plot_transmissibility()          # x_p, x_s, x_us and a_p
    ratios, accelerations = cplt.axes[0]
    assert ratios.get_ylabel() == "|x / x_r| (-)"
    assert accelerations.get_ylabel() == "|a / x_r| (1/s^2)"
    assert [line.get_label() for line in cplt.lines[0, 0]] == ["x_p/x_r", "x_s/x_r",
                                                               "x_us/x_r"]
    assert [line.get_label() for line in cplt.lines[0, 1]] == ["a_p/x_r"]
    assert "Hz" in accelerations.get_xlabel()
    velocity = mrcontrol.plot_transmissibility(
        mrcontrol.transmissibility(outputs=["x_p", "v_p", "tyre_force"]))
    assert [ax.get_ylabel() for ax in velocity.axes[0]] == [
        "|x / x_r| (-)", "|v / x_r| (1/s)", "|F / x_r| (N/m)"]


def test_phase_adds_a_row_of_axes(measured):
    cplt = mrcontrol.plot_transmissibility(phase=True)
    assert cplt.axes.shape == (2, 2)
    assert [ax.get_ylabel() for ax in cplt.axes[1]] == ["phase (deg)"] * 2
    low = cplt.lines[1, 1][0].get_ydata()[0]              # a_p / x_r -> -omega^2: 180 deg
    assert low == pytest.approx(180.0, abs=1.0)
    loop = mrcontrol.analysis.plot_loop_transmissibility(measured, phase=True)
    assert loop.axes.shape == (2, 2) and len(loop.lines[1, 0]) == 3   # linear + 2 measured


def test_legends_are_outside_the_axes(result, measured):
    for cplt in (mrcontrol.studies.plot_comparison(result),
                 mrcontrol.studies.plot_improvements(result),
                 mrcontrol.plot_transmissibility(),
                 mrcontrol.analysis.plot_loop_transmissibility(measured)):
        fig = cplt.figure
        assert fig.get_layout_engine() is not None            # constrained: nothing clipped
        fig.canvas.draw()
        box = cplt.legend.get_window_extent()
        for ax in cplt.axes.flat:
            assert not box.overlaps(ax.get_window_extent())
        inside = fig.bbox
        assert box.x0 >= inside.x0 and box.x1 <= inside.x1


def test_bad_arguments_name_themselves(measured):
    with pytest.raises(TypeError, match="data"):
        mrcontrol.plot_transmissibility({"a": 1.0})
    with pytest.raises(TypeError, match="phase"):
        mrcontrol.plot_transmissibility(phase="yes")
    with pytest.raises(TypeError, match="systems"):
        mrcontrol.analysis.plot_loop_transmissibility(1.5)
    with pytest.raises(TypeError, match="systems"):
        mrcontrol.analysis.plot_loop_transmissibility([None])
    with pytest.raises(ValueError, match="systems.*unknown controller"):
        mrcontrol.analysis.plot_loop_transmissibility({"a": "skyhok"})
    with pytest.raises(ValueError, match="none of the outputs"):
        mrcontrol.analysis.plot_loop_transmissibility(measured, output="x_us")
