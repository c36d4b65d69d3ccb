"""hybrid.plotting: flows, jumps, hybrid arcs, time domains, phase planes.

Run this file as a script to re-render the figures in docs/figures/:

    python tests/hybrid/test_plotting.py
"""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

import hybrid  # noqa: E402
from hybrid import plotting  # noqa: E402
from hybrid.plotting import (plot_flows, plot_hybrid, plot_jumps, plot_phase,  # noqa: E402
                             plot_time_domain)
from hybrid.sets import Sublevel  # noqa: E402


def ball_system(names=("height", "velocity")):
    return hybrid.HybridSystem(
        lambda x: np.array([x[1], -9.81]),
        lambda x: np.array([0.0, -0.8 * x[1]]),
        flow_set=Sublevel(lambda x: -x[0]),
        jump_set=Sublevel(lambda x: x[0]) & Sublevel(lambda x: x[1]),
        state_names=names)


def ball_solution(j_max=6, names=("height", "velocity")):
    return hybrid.solve(ball_system(names), [1.0, 0.0], (0.0, 5.0), j_max=j_max)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture
def sol():
    return ball_solution()


def flow_lines(ax):
    return [ln for ln in ax.lines if ln.get_gid() == "flow"]


def jump_collections(ax):
    return [c for c in ax.collections if c.get_gid() == "jumps"]


class TestPlotFlows:
    def test_one_line_per_segment_and_state(self, sol):
        ax = plot_flows(sol)
        assert isinstance(ax, matplotlib.axes.Axes)
        assert len(sol.segments) == 7
        assert len(ax.lines) == len(flow_lines(ax)) == 2 * len(sol.segments)

    def test_lines_follow_segments(self, sol):
        ax = plot_flows(sol, "height", refine=1)
        for line, seg in zip(ax.lines, sol.segments):
            np.testing.assert_array_equal(line.get_xdata(), seg.t)
            np.testing.assert_array_equal(line.get_ydata(), seg.x[:, 0])
            assert line.get_linestyle() == "-"

    def test_refined_lines_keep_end_points(self, sol):
        ax = plot_flows(sol, 1)
        for line, seg in zip(ax.lines, sol.segments):
            x = line.get_xdata()
            assert x[0] == seg.t_start and x[-1] == seg.t_end
            if seg.length > 0:
                assert len(x) >= 40
            assert line.get_ydata()[-1] == seg.x[-1, 1]

    def test_jumps_dashed_connectors(self, sol):
        ax = plot_flows(sol, "velocity")
        (lc,) = jump_collections(ax)
        assert isinstance(lc, LineCollection)
        segs = lc.get_segments()
        assert len(segs) == sol.jump_count
        np.testing.assert_allclose([s[0] for s in segs], np.column_stack([sol.jump_times, sol.pre_jump_states[:, 1]]))
        np.testing.assert_allclose([s[1] for s in segs], np.column_stack([sol.jump_times, sol.post_jump_states[:, 1]]))
        ls = lc.get_linestyle()[0]
        assert ls[1] is not None        # dashed: an on/off pattern
        assert len([c for c in ax.collections if c.get_gid() == "jump_markers"]) == 2

    def test_no_jumps_or_markers(self, sol):
        ax = plot_flows(sol, jumps=False, jump_markers=False)
        assert len(ax.collections) == 0

    def test_labels_from_state_names(self, sol):
        ax = plot_flows(sol, "height")
        assert ax.get_ylabel() == "height" and ax.get_xlabel() == "t"
        ax = plot_flows(sol)
        assert [t.get_text() for t in ax.get_legend().get_texts()] == ["height", "velocity"]

    def test_default_labels_without_names(self):
        s = hybrid.solve(hybrid.HybridSystem(lambda x: np.array([x[1], -9.81]),
                                             lambda x: np.array([0.0, -0.8 * x[1]]),
                                             Sublevel(lambda x: -x[0]),
                                             Sublevel(lambda x: x[0]) & Sublevel(lambda x: x[1])),
                         [1.0, 0.0], (0.0, 3.0), j_max=2)
        ax = plot_flows(s, 1)
        assert ax.get_ylabel() == "$x_{1}$"

    def test_subplots(self, sol):
        axes = plot_flows(sol, subplots=True)
        assert len(axes) == 2
        assert [a.get_ylabel() for a in axes] == ["height", "velocity"]
        assert all(len(a.lines) == len(sol.segments) for a in axes)

    def test_draws_on_given_axes_and_styles(self, sol):
        fig, ax = plt.subplots()
        out = plot_flows(sol, "height", ax=ax, color="k", lw=3, jump_kw={"color": "red"})
        assert out is ax
        assert all(ln.get_color() == "k" and ln.get_linewidth() == 3 for ln in ax.lines)
        (lc,) = jump_collections(ax)
        np.testing.assert_allclose(lc.get_colors()[0], matplotlib.colors.to_rgba("red"))

    def test_bad_states(self, sol):
        with pytest.raises(KeyError, match="position"):
            plot_flows(sol, "position")
        with pytest.raises(IndexError):
            plot_flows(sol, 5)
        with pytest.raises(TypeError):
            plot_flows(object())

    def test_zero_length_segments(self):
        """Several jumps at one instant (HyEQ Example 1.8) give one-point flow lines."""
        H = hybrid.HybridSystem(lambda x: -x, lambda x: 1.0 + np.mod(x, 2.0),
                                Sublevel(lambda x: -x[0]) & Sublevel(lambda x: x[0] - 1.0),
                                Sublevel(lambda x: abs(x[0] - 1.0)) | Sublevel(lambda x: abs(x[0] - 2.0)))
        s = hybrid.solve(H, [1.0], (0.0, 1.0), j_max=4)
        ax = plot_flows(s)
        assert len(ax.lines) == 5 and all(len(ln.get_xdata()) == 1 for ln in ax.lines)
        ax = plot_time_domain(s)
        assert len(ax.lines) == 5


class TestPlotJumps:
    def test_lines_and_connectors(self, sol):
        ax = plot_jumps(sol, "velocity")
        assert isinstance(ax, matplotlib.axes.Axes)
        assert len(ax.lines) == len(sol.segments)
        for line, seg in zip(ax.lines, sol.segments):
            assert set(line.get_xdata()) == {seg.j}
        (lc,) = jump_collections(ax)
        for (p0, p1), k in zip(lc.get_segments(), range(sol.jump_count)):
            assert p1[0] - p0[0] == 1
        assert ax.get_xlabel() == "j" and ax.get_ylabel() == "velocity"


class TestPlotTimeDomain:
    def test_horizontal_segments_at_height_j(self, sol):
        ax = plot_time_domain(sol)
        assert len(ax.lines) == len(sol.segments)
        for line, seg in zip(ax.lines, sol.segments):
            np.testing.assert_array_equal(line.get_xdata(), [seg.t_start, seg.t_end])
            np.testing.assert_array_equal(line.get_ydata(), [seg.j, seg.j])
        (lc,) = jump_collections(ax)
        assert len(lc.get_segments()) == sol.jump_count
        assert ax.get_xlabel() == "t" and ax.get_ylabel() == "j"


class TestPlotHybrid:
    def test_3d_arc(self, sol):
        ax = plot_hybrid(sol, "height")
        assert ax.name == "3d"
        assert len(ax.lines) == len(sol.segments)
        for line, seg in zip(ax.lines, sol.segments):
            xs, ys, zs = line.get_data_3d()
            assert set(np.asarray(ys).tolist()) == {seg.j}
            assert xs[0] == seg.t_start and zs[0] == seg.x[0, 0]
        assert ax.get_zlabel() == "height" and ax.get_xlabel() == "t" and ax.get_ylabel() == "j"
        assert len(jump_collections(ax)) == 1

    def test_needs_3d_axes(self, sol):
        fig, ax = plt.subplots()
        with pytest.raises(ValueError, match="3-D"):
            plot_hybrid(sol, ax=ax)


class TestPlotPhase:
    def test_phase_plane(self, sol):
        ax = plot_phase(sol, "height", "velocity", refine=1)
        assert len(ax.lines) == len(sol.segments)
        for line, seg in zip(ax.lines, sol.segments):
            np.testing.assert_array_equal(line.get_xdata(), seg.x[:, 0])
            np.testing.assert_array_equal(line.get_ydata(), seg.x[:, 1])
        assert ax.get_xlabel() == "height" and ax.get_ylabel() == "velocity"
        (lc,) = jump_collections(ax)
        assert len(lc.get_segments()) == sol.jump_count


@pytest.mark.parametrize("plot", [
    lambda s: plot_flows(s),
    lambda s: plot_flows(s, subplots=True)[0],
    lambda s: plot_jumps(s),
    lambda s: plot_time_domain(s),
    lambda s: plot_hybrid(s),
    lambda s: plot_phase(s),
])
def test_saves_png(plot, sol, tmp_path):
    ax = plot(sol)
    path = tmp_path / "figure.png"
    ax.figure.savefig(path, dpi=60)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000


def render_docs_figures(outdir="docs/figures"):
    """The bouncing-ball figures of the documentation."""
    import pathlib

    out = pathlib.Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    s = hybrid.solve(ball_system(), [1.0, 0.0], (0.0, 5.0), j_max=12)
    paths = []
    for name, draw in [("bouncing_ball_flows", lambda: plot_flows(s, subplots=True)[0]),
                       ("bouncing_ball_time_domain", lambda: plot_time_domain(s)),
                       ("bouncing_ball_hybrid_arc", lambda: plot_hybrid(s, "height"))]:
        ax = draw()
        ax.figure.suptitle(f"bouncing ball: {name.split('_', 2)[-1].replace('_', ' ')}")
        ax.figure.savefig(out / f"{name}.png", dpi=110)
        plt.close(ax.figure)
        paths.append(out / f"{name}.png")
    return paths


def test_render_docs_figures(tmp_path):
    paths = render_docs_figures(tmp_path)
    assert all(p.stat().st_size > 1000 for p in paths)


def test_state_label():
    s = ball_solution(j_max=1)
    assert plotting.state_label(s, 0) == "height"


if __name__ == "__main__":
    for p in render_docs_figures():
        print(p)
