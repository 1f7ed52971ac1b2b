"""Figures of the fuzzy subpackage (Agg backend, smoke and content checks)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from mrcontrol.fuzzy import plot_membership, plot_rule_table, plot_surface  # noqa: E402
from mrcontrol.paper import paper_fuzzy_system  # noqa: E402


def test_membership_plot_has_one_line_per_term():
    fis = paper_fuzzy_system()
    ax = plot_membership(fis.outputs[0]).axes[0, 0]
    assert len(ax.lines) == 7 and ax.get_xlabel() == "C"
    plt.close("all")


@pytest.mark.parametrize("kind", ["3d", "contour"])
def test_surface_plot(kind):
    ax = plot_surface(paper_fuzzy_system(), kind=kind, n=11).axes[0, 0]
    assert ax.get_xlabel() == "Vs" and ax.get_ylabel() == "Vrel"
    plt.close("all")
    with pytest.raises(ValueError, match="kind"):
        plot_surface(paper_fuzzy_system(), kind="wire")


def test_rule_table_plot_shows_table_2():
    ax = plot_rule_table(paper_fuzzy_system()).axes[0, 0]
    texts = [t.get_text() for t in ax.texts]
    assert len(texts) == 25 and texts[0] == "PL" and texts[-1] == "NL"
    plt.close("all")
