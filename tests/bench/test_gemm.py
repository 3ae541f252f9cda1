"""``bench rqn``'s efficiency: an RQN update's counted matrix-product FLOPs and the same products timed as GEMMs."""

from __future__ import annotations

from physlearn.bench.gemm import TimedGemms, flops, rqn_update_gemms


def test_an_updates_flops_are_its_lstm_and_head_products_counted_by_hand():
    # batch 2, hidden 3, 5 frames of 34 inputs, 6 actions.
    # one RQN forward: input projection 2*(2*5)*34*(4*3) = 8160, recurrent 5 * 2*2*3*12 = 720, head 2*2*3*6 = 72
    online = 8160 + 720 + 72
    # PairedQ, hidden 6 and 12 outputs: 2*10*34*24 = 16320, 5 * 2*2*6*24 = 2880, head 2*2*6*12 = 288
    paired = 16320 + 2880 + 288
    # the online network's forward, then its backward: two products of the same FLOPs for each
    assert flops(rqn_update_gemms(batch=2, hidden=3, double=True)) == paired + 3 * online
    assert flops(rqn_update_gemms(batch=2, hidden=3, double=False)) == online + 3 * online
    # the figure for the comparison's update: about 147 MFLOP at batch 512, hidden 22
    assert round(flops(rqn_update_gemms(512, 22)) / 1e6) == 147


def test_the_timed_gemms_rate_is_their_flops_over_their_time():
    timed = TimedGemms(rqn_update_gemms(batch=4, hidden=3), seed=0)
    timed.run(0.05)
    assert timed.rounds > 0 and timed.seconds >= 0.05
    assert timed.flops_per_s == timed.rounds * flops(timed.gemms) / timed.seconds
    # outputs of the products' shapes, so each is a real (m, k) x (k, n)
    assert [tuple(out.shape) for out in timed.outputs] == [(g.m, g.n) for g in timed.gemms]
