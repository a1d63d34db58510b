"""Weights from a Python learner to Python collectors over the run's weights service."""

from __future__ import annotations

import pickle

import sacnav


def test_weights_reach_subscribers_versioned_and_checked(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    try:
        early = sacnav.WeightsSubscriber(run)
        other = sacnav.WeightsSubscriber(run, network="another-net")
        pub = sacnav.WeightsPublisher(run)
        assert early.newest() is None
        blob = pickle.dumps({"layer.weight": list(range(1000))})
        pub.publish(blob, 7)
        got = early.newest()
        assert got == (7, blob)
        assert early.newest() is None
        # Another network's collectors refuse it.
        assert other.newest() is None and other.refused == 1
        # A subscriber that attaches later gets the newest blob.
        pub.publish(bytearray(b"v8"), 8)
        late = sacnav.WeightsSubscriber(run)
        pub.serve_late_subscribers()
        assert late.newest() == (8, b"v8")
        assert early.newest() == (8, b"v8")
        pub.close()
        early.close()
        other.close()
        late.close()
    finally:
        from conftest import clean_run

        clean_run(run)
