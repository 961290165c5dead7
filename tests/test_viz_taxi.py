import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from hrl_from_scratch.envs import TABLE2_LAYOUT, TABLE4_LAYOUT, Taxi1D, VectorTaxi  # noqa: E402
from hrl_from_scratch.viz.taxi import plot_track, track_state  # noqa: E402


def test_plot_track_draws_figs_24_and_30():
    fig, (a, b) = plt.subplots(2, 1)
    out_fig, out_ax = plot_track(TABLE2_LAYOUT, ax=a)
    assert out_fig is fig and out_ax is a
    plot_track(TABLE4_LAYOUT, ax=b)
    texts = [t.get_text() for t in a.texts]
    assert "4\n0010" in texts and "2\n0100" in texts and "8\n0001" in texts
    assert a.get_title() == "cart at 1, base at 1, packet at 7"
    assert b.get_title() == "cart at 1, base at 7, packet none"
    # one patch fewer without a packet on the ground
    assert len(a.patches) == len(b.patches) + 1
    plt.close(fig)


def test_plot_track_reads_single_and_vector_infos():
    env = Taxi1D(10)
    env.reset(options={"layout": TABLE2_LAYOUT})
    for a in [1] * 6 + [2]:
        *_, info = env.step(a)
    fig, ax = plot_track(info)
    assert ax.get_title() == "cart at 7, base at 1, packet on the cart"
    plt.close(fig)
    vec = VectorTaxi([6, 10], seed=0)
    _, vinfo = vec.reset(options={"layouts": [None, TABLE2_LAYOUT]})
    assert track_state(vinfo, track=1) == (10, 1, False, 7, 1)
    fig, ax = plot_track(vinfo, track=1, title="track 1")
    assert ax.get_title() == "track 1" and ax.get_xlim()[1] == pytest.approx(10.4)
    plt.close(fig)


def test_bad_sources_raise():
    with pytest.raises(ValueError, match="source"):
        plot_track(np.zeros(4))
