"""What the vector environments' tests share: results compared to the byte."""

import numpy as np


def assert_identical(ours, peer, where=""):
    """Equal types, keys, dtypes, shapes and bytes, through tuples, lists, dicts and object
    arrays."""
    if isinstance(peer, (tuple, list)):
        assert isinstance(ours, type(peer)) and len(ours) == len(peer), where
        for i, (a, b) in enumerate(zip(ours, peer)):
            assert_identical(a, b, f"{where}[{i}]")
    elif isinstance(peer, dict):
        assert isinstance(ours, dict) and list(ours) == list(peer), where
        for key in peer:
            assert_identical(ours[key], peer[key], f"{where}[{key!r}]")
    elif isinstance(peer, np.ndarray):
        assert isinstance(ours, np.ndarray), where
        assert (ours.dtype, ours.shape) == (peer.dtype, peer.shape), where
        if peer.dtype == object:
            for i, item in enumerate(peer):
                assert_identical(ours[i], item, f"{where}[{i}]")
        else:
            assert ours.tobytes() == peer.tobytes(), where
    else:
        assert type(ours) is type(peer) and ours == peer, where
