"""The link's seq bookkeeping (shipcrane_drake/hil/sequence.py): each kind of arrival classified and counted,
checked against a brute-force account of which numbers were sent, seen and used."""

import numpy as np
import pytest

from shipcrane_drake.hil.sequence import DUPLICATE, LATE, NEW, REPEAT, SequenceTracker


def test_each_kind_of_arrival_is_named_and_counted():
    tracker = SequenceTracker()
    kinds = [tracker.receive(s) for s in (1, 2, 2, 5, 3, 3, 6, 1)]
    assert kinds == [NEW, NEW, DUPLICATE, NEW, LATE, REPEAT, NEW, REPEAT]
    c = tracker.counts
    assert (c.received, c.new, c.duplicate, c.late, c.repeat, c.newest_seq) == (8, 4, 1, 1, 2, 6)
    assert c.lost == 1  # 4 never came; 3 came late


def test_counts_equal_a_brute_force_account_of_a_lossy_reordering_link(rng):
    """Messages 1..2000 through a link that loses 5 %, duplicates 3 % and delays 4 % by up to 20 places."""
    sent = np.arange(1, 2001)
    arrivals = []
    for s in sent:
        if rng.random() < 0.05:
            continue
        copies = 2 if rng.random() < 0.03 else 1
        delay = rng.integers(1, 21) if rng.random() < 0.04 else 0
        arrivals += [(s + delay + 0.5 * k, s) for k in range(copies)]
    order = [s for _, s in sorted(arrivals)]
    tracker = SequenceTracker()
    kinds = [tracker.receive(s) for s in order]
    newest, seen, expected = 0, set(), []
    for s in order:  # the definitions, one by one
        if s > newest:
            expected.append(NEW)
        elif s == newest:
            expected.append(DUPLICATE)
        elif s not in seen:
            expected.append(LATE)
        else:
            expected.append(REPEAT)
        seen.add(s)
        newest = max(newest, s)
    assert kinds == expected
    c = tracker.counts
    assert c.received == len(order) and c.new + c.duplicate + c.late + c.repeat == c.received
    assert c.lost == len(set(range(1, newest + 1)) - seen)  # never received at all
    used = [s for s, kind in zip(order, kinds) if kind == NEW]
    assert used == sorted(set(used))  # only ever newer messages are used


def test_a_late_message_older_than_the_window_is_stale_and_a_bad_seq_is_refused():
    tracker = SequenceTracker(window=10)
    assert tracker.receive(1) == NEW and tracker.receive(50) == NEW
    assert tracker.counts.lost == 48
    assert tracker.receive(45) == LATE and tracker.counts.lost == 47
    assert tracker.receive(30) == REPEAT  # outside the window: not known to be missing, stale either way
    with pytest.raises(ValueError, match=r"seq: 0 must be >= 1"):
        tracker.receive(0)
    with pytest.raises(ValueError, match=r"window: 0 must be >= 1"):
        SequenceTracker(window=0)
