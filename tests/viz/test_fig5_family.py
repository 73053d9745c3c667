"""Fig. 5 as a family: one curve per beta, from a per-configuration table."""

import math

import pandas as pd
import pytest

from undulate.viz.fig5_family import beta_label, draw_fig5_family, fig5_family, perturbation_column


def family_table():
    rows = []
    for beta in ("golden", 0.5, "2/3"):
        for i, ratio in enumerate((0.0, 1.0, 2.0)):
            rows.append(
                {
                    "config_index": len(rows),
                    "terrain.beta": beta,
                    "terrain.gamma_over_delta": ratio,
                    "D_per_period_mean_lambda": 1.0 - 0.3 * i,
                    "D_per_period_std_lambda": 0.2,
                    "n_D_per_period": 16,
                }
            )
    return pd.DataFrame(rows)


def test_three_beta_curves_with_standard_errors():
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    draw_fig5_family(family_table(), ax)
    lines = ax.get_lines()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        r"$\beta$ = golden (n = 16)",
        r"$\beta$ = 1/2 (n = 16)",
        r"$\beta$ = 2/3 (n = 16)",
    ]
    assert len(lines) >= 3 and list(lines[0].get_ydata()) == pytest.approx([1.0, 0.7, 0.4])
    bars = ax.containers[0].lines[2][0].get_segments()  # error bar of the first point
    assert bars[0][1][1] - bars[0][0][1] == pytest.approx(2 * 0.2 / math.sqrt(16))
    assert fig5_family(family_table()).axes[0].get_xlabel() == r"$\Gamma/\Delta$"


def test_beta_labels_and_missing_axes():
    assert [beta_label(b) for b in ("golden", "1/2", 0.6666666666666666, 0.3)] == [
        "golden",
        "1/2",
        "2/3",
        "0.3",
    ]
    with pytest.raises(ValueError, match="does not sweep beta"):
        perturbation_column(family_table().drop(columns="terrain.beta"))
    with pytest.raises(ValueError, match="sweeps none of"):
        perturbation_column(family_table().drop(columns="terrain.gamma_over_delta"))


def test_the_drawn_figure_keeps_its_axis_labels_inside():
    """Drawn as plain savefig draws it (no tight box), both axis labels lie within the image."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    figure = fig5_family(family_table())
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    renderer = canvas.get_renderer()
    for label in (figure.axes[0].xaxis.label, figure.axes[0].yaxis.label):
        box = label.get_window_extent(renderer)
        assert box.x0 >= 0 and box.y0 >= 0, label.get_text()
