"""ADD on random roads: the old and new defaults and the ISO C designs against the passive car.

Prints the seat's ISO 2631-1 ``a_w`` (m/s^2, mean of 3 seeds) on ISO 8608
class C roads of 20 s at 10 and 20 m/s (:func:`mrcontrol.compare_on_roads`),
and each controller's change against the passive car. "ideal damper" rows
replace the MR damper by a viscous one, ``F_MR = c v_rel`` with ``c`` in
[0, 4000] N s/m set by the current, the damper ADD was derived for. "old" is the switching
width of ADD and SH-ADD before the fix (0.5 m^2/s^3), "iso_c" the designs of
:data:`mrcontrol.paper.ROAD_DESIGNS` (tuned on other seeds,
:func:`mrcontrol.paper.tune_for_roads`). Run::

    python benchmarks/add_random_roads.py            # about a minute with JAX
"""

import warnings

import mrcontrol as m
from mrcontrol.blocks.declaration import make_block


def _viscous(t, x, u, p):
    return (p["c_per_amp"] * u[1] * u[0])[None]          # inputs v_rel, i


def ideal_damper(c_max=4000.0):
    """A viscous damper ``F_MR = c_max i v_rel`` for a current ``i`` in [0, 1] A."""
    return make_block(None, _viscous, inputs=["v_rel", "i"], outputs=["F_MR"], name="damper",
                      params={"c_per_amp": c_max}, feedthrough={"F_MR": ("v_rel", "i")},
                      key=("ideal viscous damper", c_max))


CONTROLLERS = {
    "passive": None,
    "constant 0 A": m.constant_current(0.0),
    "skyhook": m.skyhook(),
    "skyhook (paper step)": m.paper.tuned_controller("skyhook"),
    "add (old, width 0.5)": m.add_controller(width=0.5),
    "add": m.add_controller(),
    "sh_add (old, width 0.5)": m.sh_add(width=0.5),
    "sh_add": m.sh_add(),
    **{f"{name} (iso_c)": m.paper.tuned_controller(name, design="iso_c")
       for name in ("add", "sh_add", "skyhook", "groundhook", "hybrid")},
    "add, ideal damper": m.closed_loop(m.add_controller(width=0.0, i_max=1.0),
                                       damper=ideal_damper(), i_max=1.0),
    "passive + ideal 4000 N s/m": m.closed_loop(m.constant_current(1.0, i_max=1.0),
                                                damper=ideal_damper(), i_max=1.0),
}


def table(duration=20.0, seeds=(0, 1, 2), speeds=(10, 20)):
    """The mean ``a_w`` by controller and speed (a pandas DataFrame)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)     # lift-off warnings: none on class C
        frame = m.compare_on_roads(CONTROLLERS, "C", speeds, duration, seeds=seeds,
                                   metrics=("a_w",))
    mean = frame.groupby(["controller", "speed"], sort=False)["a_w"].mean().unstack("speed")
    return mean.loc[list(CONTROLLERS)]


def main():
    mean = table()
    passive = mean.loc["passive"]
    print(f"{'controller':28s}" + "".join(f"  a_w {v:g} m/s  change" for v in mean.columns))
    for name, row in mean.iterrows():
        cells = "".join(f"  {row[v]:10.3f}  {100 * (row[v] / passive[v] - 1):+6.1f} %"
                        for v in mean.columns)
        print(f"{name:28s}{cells}")


if __name__ == "__main__":
    main()
