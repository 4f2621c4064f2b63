from __future__ import annotations

import sidestep
from sidestep import plot


def test_trajectory_and_controls_figure(tmp_path):
    sim = sidestep.load("mitjans_multi").simulator("potential_field")
    (ep,) = sim.run()
    fig = plot.figure(ep, sim.world, rays_at=[1.0, 3.0], title="mitjans_multi")
    out = plot.save(fig, tmp_path / "f.png")
    assert out.stat().st_size > 20_000
    ax = plot.plot_episode(ep, sim.world)
    # the path, the start and goal markers are drawn on the world
    assert len(ax.lines) >= 3 and len(ax.patches) >= 3


def test_multi_agent_animation(tmp_path):
    sim = sidestep.load("swap").simulator(sim={"t_max": 1.0})
    eps = sim.run()
    out = plot.animate(eps, sim.world, tmp_path / "swap.gif", max_frames=10)
    assert out == tmp_path / "swap.gif" and out.stat().st_size > 1000
    assert out.read_bytes()[:6] in (b"GIF87a", b"GIF89a")


def test_animation_writes_the_format_named_or_refuses(tmp_path, monkeypatch):
    import matplotlib
    import pytest
    from matplotlib import animation

    from sidestep.core.errors import SidestepError

    sim = sidestep.load("mitjans_bug").simulator(sim={"t_max": 0.5})
    (ep,) = sim.run()
    with pytest.raises(SidestepError, match="unknown animation format '.xyz'"):
        plot.animate(ep, sim.world, tmp_path / "a.xyz", max_frames=3)
    if animation.writers.is_available("ffmpeg"):
        out = plot.animate(ep, sim.world, tmp_path / "a.mp4", max_frames=3)
        assert out == tmp_path / "a.mp4" and out.stat().st_size > 0
    monkeypatch.setitem(matplotlib.rcParams, "animation.ffmpeg_path", str(tmp_path / "no-ffmpeg"))
    with pytest.raises(SidestepError, match="ffmpeg"):
        plot.animate(ep, sim.world, tmp_path / "b.mp4", max_frames=3)
    assert sorted(p.name for p in tmp_path.iterdir()) in ([], ["a.mp4"])  # nothing written instead
