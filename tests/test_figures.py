"""Figures read at a glance: what can be checked of that, checked on every figure.

* no two texts overlap (tick labels, axis labels, titles, legend entries), and every text is
  inside the figure;
* tick labels are plain numbers (no ``10^{-1}`` or ``2.6x10^1``);
* legends sit outside every panel's data area;
* every method has its own colour, and none is grey;
* episodes with no violation are inside the plot (the zero of the violation axis is visible);
* titles name the paths, the plant and the sea;
* the episode figure's legend names every line drawn.
"""

from __future__ import annotations

import colorsys
import itertools

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.text import Text

from redundancy.bench import plot_error_vs_violations, plot_latency
from redundancy.figures import METHOD_ORDER, PALETTE, method_colours, plain_ticks, sea_label

METHODS = ("pinv", "dls", "condition", "qp-pinv", "qp-dls", "qp-condition")
MPCS = ("mpc", "mpc-nopred", "mpc-oracle")


def _rows() -> list[dict]:
    """A sweep's rows: every method and MPC variant, both plants, two seas, both sizes."""
    rng = np.random.default_rng(0)
    rows = []
    for plant, sea, trajectory, size in itertools.product(
        ("kinematic", "hydraulic"), ("moderate", "still"), ("circle", "square"),
        ("nominal", "stretched"),
    ):
        for label in METHODS + MPCS:
            reactive = label in METHODS
            limits_kept = label.startswith(("qp", "mpc")) or label == "condition"
            steps = 0 if (limits_kept or size == "nominal") else int(rng.integers(1, 600))
            rows.append(
                {
                    "method": label,
                    "controller": "reactive" if reactive else label,
                    "plant": plant,
                    "trajectory": trajectory,
                    "size": size,
                    "sea_state": sea,
                    "seed": 0,
                    "duration": 20.0,
                    "dt": 0.01,
                    "rms_error_m": float(rng.uniform(1e-4, 0.05)) if sea != "still" else 0.0,
                    "violation_steps": steps,
                    "solve_us_median": float(rng.uniform(5, 800)),
                    "solve_us_p99": float(rng.uniform(800, 3000)),
                    "error": "",
                }
            )
    return rows


def _draw(fig):
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def _texts(fig, renderer):
    """Every text drawn: tick labels of the ticks inside the view, and all other texts."""
    ticks = set()
    drawn_ticks = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                ticks.update({id(tick.label1), id(tick.label2)})
            for tick in axis._update_ticks():  # the ticks matplotlib draws (inside the view)
                drawn_ticks.update({id(tick.label1), id(tick.label2)})
    out = []
    for text in fig.findobj(Text):
        if not text.get_visible() or not text.get_text().strip():
            continue
        if text.axes is not None and not text.axes.get_visible():
            continue
        if id(text) in ticks and id(text) not in drawn_ticks:
            continue
        out.append((text, text.get_window_extent(renderer)))
    return out


def _overlaps(fig):
    """Pairs of texts whose boxes overlap by more than a pixel, and texts outside the figure."""
    renderer = _draw(fig)
    texts = _texts(fig, renderer)
    bad = []
    for (a, box_a), (b, box_b) in itertools.combinations(texts, 2):
        box_a_small = box_a.expanded(1.0, 1.0).padded(-1.0)
        box_b_small = box_b.expanded(1.0, 1.0).padded(-1.0)
        if box_a_small.overlaps(box_b_small):
            bad.append((a.get_text(), b.get_text()))
    frame = fig.bbox.padded(1.0)
    outside = [
        t.get_text()
        for t, box in texts
        if not (frame.contains(box.x0, box.y0) and frame.contains(box.x1, box.y1))
    ]
    return bad, outside


def _assert_reads(fig):
    bad, outside = _overlaps(fig)
    assert not bad, f"overlapping texts: {bad[:5]}"
    assert not outside, f"texts outside the figure: {outside[:5]}"
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        for label in ax.get_xticklabels() + ax.get_yticklabels():
            text = label.get_text()
            assert not any(mark in text for mark in ("$", "^", "times", "\u00d7")), text
    legends = [a for a in fig.findobj(Legend)]
    assert legends
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent(renderer)), "legend over a panel"


def _is_grey(colour) -> bool:
    r, g, b = to_rgb(colour)
    return colorsys.rgb_to_hsv(r, g, b)[1] < 0.25


def test_palette_is_distinct_and_never_grey():
    rgb = [np.array(to_rgb(c)) for c in PALETTE]
    assert len(PALETTE) >= len(METHOD_ORDER) + 2
    for a, b in itertools.combinations(rgb, 2):
        assert np.linalg.norm(a - b) > 0.25
    assert not any(_is_grey(c) for c in PALETTE)


def test_method_colours_are_stable_and_distinct():
    few = method_colours(["qp-dls", "pinv"])
    many = method_colours([*METHOD_ORDER, "mine", "yours"])
    assert few["qp-dls"] == many["qp-dls"] and few["pinv"] == many["pinv"]
    assert len(set(many.values())) == len(many)


def test_sea_label_names_height_and_period():
    assert sea_label("moderate") == "moderate sea (Hs 0.20 m, Tp 2.21 s)"
    assert "at rest" in sea_label("still")
    assert "0.16 Hz" in sea_label("thesis-regular")


def test_plain_ticks_on_log_axes():
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.subplots()
    ax.plot([1e-3, 1e2], [0.01, 100.0])
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain_ticks(ax)
    _draw(fig)
    labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    assert "0.01" in labels and "100" in labels


@pytest.mark.parametrize("panels", ["all", "one"])
def test_headline_figure_reads_at_a_glance(panels):
    rows = _rows()
    if panels == "one":
        rows = [r for r in rows if r["plant"] == "kinematic" and r["sea_state"] == "moderate"]
    fig = plot_error_vs_violations(rows)
    _assert_reads(fig)
    # one colour per method and MPC variant, never grey
    legend = fig.legends[0]
    colours = {}
    for handle, text in zip(legend.legend_handles, legend.get_texts(), strict=True):
        if text.get_text() in METHODS + MPCS:
            colours[text.get_text()] = to_rgb(handle.get_color())
    assert set(colours) == set(METHODS + MPCS)
    assert len(set(colours.values())) == len(colours)
    assert not any(_is_grey(c) for c in colours.values())
    # the episodes at zero violations are inside the panel, off its left edge
    for ax in fig.axes:
        assert ax.get_xlim()[0] < 0.0 < ax.get_xlim()[1]
        offsets = np.vstack([c.get_offsets() for c in ax.collections if len(c.get_offsets())])
        assert (offsets[:, 0] == 0.0).any()
        assert ax.get_title()
    # titles: the paths in the figure's title, plant and sea (with Hs, Tp) in each panel's
    title = fig.get_suptitle()
    assert "circle" in title and "square" in title
    titles = [ax.get_title() for ax in fig.axes]
    assert any("kinematic plant" in t and "Hs 0.20 m" in t for t in titles)


def test_latency_figure_reads_at_a_glance():
    fig = plot_latency(_rows())
    _assert_reads(fig)
    assert "circle" in fig.get_suptitle()
    edge = {}
    for ax in fig.axes:
        for patch in ax.patches:
            edge.setdefault(to_rgb(patch.get_edgecolor()), 0)
    assert len(edge) == len(METHODS + MPCS)
    assert not any(_is_grey(c) for c in edge)


@pytest.fixture(scope="module")
def episode():
    from redundancy.episode import Scenario, run_episode

    scenario = Scenario(
        method="qp-dls", trajectory="circle", size="stretched", sea_state="still",
        duration=2.0, settle=0.5, warmup=0.0,
    )
    return run_episode(scenario)


def test_episode_figure_legend_names_every_line(episode):
    fig = episode.plot()
    _assert_reads(fig)
    drawn = set()
    for ax in fig.axes:
        for artist in [*ax.lines, *ax.patches]:
            label = artist.get_label()
            assert not label.startswith("_") or isinstance(artist, Line2D), label
            if not label.startswith("_"):
                drawn.add(label)
    # every line drawn carries a label, except the second of each stroke pair (same style)
    unlabelled = [
        line for ax in fig.axes for line in ax.lines if line.get_label().startswith("_")
    ]
    assert len(unlabelled) == 3  # one per joint panel: the other stroke end
    legend = fig.legends[0]
    entries = {t.get_text() for t in legend.get_texts()}
    assert entries == drawn
    title = fig.get_suptitle()
    assert "qp-dls" in title and "kinematic plant" in title and "circle (stretched)" in title
    assert "still water" in title
