"""Blocks written as rows (``make_block(rows=True)``): stacked for python-control only."""

import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol.blocks import block_info, make_block, namespace
from mrcontrol.engine import system_graph

# the plant's unused outputs in the hand-wired loop
pytestmark = pytest.mark.filterwarnings("ignore:Unused output")

ROAD = mrcontrol.step(0.05, 0.1)
DAMPER = mrcontrol.paper.paper_damper()


def _lagged_skyhook(rows, name="ctl"):
    """Skyhook on a lagged v_s, with a constant second state and a constant output.

    ``rows=True``: the functions return rows, the constant ones plain numbers;
    ``rows=False``: the same law returning stacked arrays.
    """
    def updfcn(t, x, u, params):
        xp = namespace(x, u)
        values = ((u[0] - x[0]) / 0.005, 0.0)
        return values if rows else xp.stack(xp.broadcast_arrays(*map(xp.asarray, values)))

    def outfcn(t, x, u, params):
        xp = namespace(x, u)
        values = (params["gain"] * x[0] + x[1], 1.5)
        return values if rows else xp.stack(xp.broadcast_arrays(*map(xp.asarray, values)))

    return make_block(updfcn, outfcn, inputs=["v_s"], outputs=["F_desired", "bias"],
                      states=["z", "w"], name=name, params={"gain": 2500.0},
                      feedthrough={}, key=("lagged_skyhook", rows), rows=rows)


def _loop(rows, sample_time=None):
    controller = _lagged_skyhook(rows)
    if sample_time is not None:
        controller = mrcontrol.sampled(controller, sample_time)
    branch = mrcontrol.damper.loop_branch(DAMPER)
    blocks = [mrcontrol.quarter_car(), controller,
              mrcontrol.damper.damper_inverse(DAMPER, branch=branch),
              mrcontrol.damper.current_driver(), mrcontrol.damper.mr_damper(DAMPER, branch=branch)]
    return control.interconnect(
        blocks, connections=[
            ["ctl.v_s", "plant.v_s"], ["inverse.F_desired", "ctl.F_desired"],
            ["inverse.v_rel", "plant.v_rel"], ["driver.i_cmd", "inverse.i_cmd"],
            ["damper.i", "driver.i"], ["damper.v_rel", "plant.v_rel"],
            ["plant.F_MR", "damper.F_MR"]],
        inplist=["plant.x_r"], inputs=["x_r"],
        outlist=["plant.a_p", "plant.x_s", "damper.F_MR", "ctl.bias"],
        outputs=["a_p", "x_s", "F_MR", "bias"], name="rows_loop")


def test_python_control_gets_the_rows_stacked():
    block = _lagged_skyhook(True)
    info = block_info(block)
    assert info.output_rows is not None and info.update_rows is not None
    x, u = np.array([0.1, 0.0]), np.array([0.3])
    np.testing.assert_array_equal(block.outfcn(0.0, x, u, {}), [250.0, 1.5])
    np.testing.assert_allclose(block.updfcn(0.0, x, u, {}), [40.0, 0.0], rtol=1e-15)
    # a batch: the numbers broadcast over it
    xb, ub = np.array([[0.1, 0.2, 0.3], [0.0, 0.0, 0.0]]), np.array([[0.3, 0.3, 0.3]])
    out = block.outfcn(0.0, xb, ub, {})
    assert out.shape == (2, 3)
    np.testing.assert_array_equal(out[1], [1.5, 1.5, 1.5])
    # the engine calls the rows themselves
    leaf = next(leaf for leaf in system_graph(_loop(True)).leaves if leaf.name == "ctl")
    leaf_info = block_info(leaf.block)
    assert leaf.outfcn is leaf_info.output_rows and leaf.updfcn is leaf_info.update_rows


def test_the_plant_is_written_as_rows():
    plant = mrcontrol.quarter_car()
    rows = block_info(plant).output_rows
    x = np.array([[0.01, 0.02], [0.02, 0.01], [0.0, 0.005], [0.1, 0.0], [0.0, 0.2],
                  [0.3, 0.1]])
    u = np.array([[0.05, 0.0], [100.0, -50.0]])
    values = rows(0.0, x, u, plant.params)
    assert len(values) == plant.noutputs
    np.testing.assert_array_equal(np.stack(values), plant.outfcn(0.0, x, u, plant.params))
    expected = mrcontrol.model.plant_outputs(x, u, mrcontrol.QuarterCarParams())
    np.testing.assert_array_equal(np.stack(values), expected)


@pytest.mark.slow
@pytest.mark.parametrize("sample_time", [None, 1e-3])
def test_rows_and_arrays_give_the_same_response_on_every_engine(sample_time):
    engines = [e for e in ("numpy", "jax") if e in mrcontrol.engine.available_engines()]
    for engine in engines:
        as_rows = mrcontrol.simulate(_loop(True, sample_time), ROAD, 0.3, engine=engine)
        as_arrays = mrcontrol.simulate(_loop(False, sample_time), ROAD, 0.3, engine=engine)
        # the same arithmetic, only stacked elsewhere
        np.testing.assert_allclose(as_rows.outputs, as_arrays.outputs, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(as_rows.outputs["bias"], 1.5)
    if sample_time is None:
        # and python-control (adaptive RK45, the stacked functions) agrees with the
        # engine to RK4's error at 1 ms (as in test_engine's user-wired loop); 0.1 s
        # after the step (measured: x_s within 8e-5 of its peak, RMS a_p 8e-5)
        reference = mrcontrol.simulate(_loop(True), ROAD, 0.2, engine="python-control",
                                       solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-10})
        numpy_run = mrcontrol.simulate(_loop(True), ROAD, 0.2, engine="numpy")
        scale = np.abs(reference.outputs["x_s"]).max()
        assert np.abs(numpy_run.outputs["x_s"] - reference.outputs["x_s"]).max() <= 2e-3 * scale
        assert mrcontrol.rms(numpy_run, "a_p") == pytest.approx(
            mrcontrol.rms(reference, "a_p"), rel=5e-3)


@pytest.mark.slow
def test_the_plant_declares_its_derivative_among_its_outputs(monkeypatch):
    from mrcontrol.engine import graph as graph_module

    loop = mrcontrol.paper_closed_loop()
    plant = next(leaf for leaf in system_graph(loop).leaves if leaf.name == "plant")
    assert [plant.block.output_labels[k] for k in plant.derivative_outputs] == \
        ["v_p", "v_s", "v_us", "a_p", "a_s", "a_us"]
    with_outputs = mrcontrol.simulate(loop, ROAD, 0.3, engine="numpy")
    # the same loop with the plant's update function called: equal to rounding
    monkeypatch.setattr(graph_module, "_checked_derivative_outputs", lambda *args: None)
    called = mrcontrol.simulate(mrcontrol.paper_closed_loop(), ROAD, 0.3, engine="numpy")
    np.testing.assert_allclose(with_outputs.outputs, called.outputs, rtol=1e-12, atol=1e-12)


def test_a_wrong_derivative_declaration_is_an_error_that_names_the_block():
    def updfcn(t, x, u, params):
        return (-x[0] / 0.01,)

    def outfcn(t, x, u, params):
        return (x[0] / 0.01,)            # the sign is wrong

    block = make_block(updfcn, outfcn, inputs=["u"], outputs=["rate"], states=["s"],
                       name="lag", rows=True, derivative_outputs=["rate"], feedthrough={})
    with pytest.raises(ValueError, match="block 'lag' declares derivative_outputs"):
        system_graph(block)
    with pytest.raises(ValueError, match="one output per state"):
        make_block(updfcn, outfcn, inputs=["u"], outputs=["rate"], states=["s"], name="lag",
                   rows=True, derivative_outputs=["rate", "rate"])
