"""What the ``seq`` numbers of the messages received on one channel say about the link.

Both halves number what they send 1, 2, 3, ... (``arm_status_t.seq``; a
command echoes the status's as ``status_seq``). LCM gives no delivery
guarantee: over UDP multicast a message may be lost, and a receive queue
that is full keeps its oldest message, so a receiver can be handed an old
one after a newer one. A receiver acts only on a message newer than every
one it has used, and counts the rest, so that nothing stale is used
silently:

- **new**: ``seq`` above the newest seen; the gap below it counts as
  ``lost`` (a message that arrives later after all is then ``late``, and
  taken off ``lost``);
- **duplicate**: the newest seen, again;
- **late** (out of order): below the newest seen, not seen before;
- **repeat**: below the newest seen and seen before (a resent old message).

Only a new message is to be used. :class:`SequenceTracker` keeps the counts
for the transport section of a run's record.
"""

import dataclasses

NEW, DUPLICATE, LATE, REPEAT = "new", "duplicate", "late", "repeat"


@dataclasses.dataclass
class LinkCounts:
    """Messages received on one channel, by what their seq said (:mod:`shipcrane_drake.hil.sequence`)."""

    received: int = 0
    new: int = 0
    duplicate: int = 0
    late: int = 0
    repeat: int = 0
    lost: int = 0  # seqs skipped by a new message and not received since (or received older than the window)
    newest_seq: int = 0  # 0: nothing received

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


class SequenceTracker:
    """Classifies each received ``seq`` (module docstring) and counts them.

    ``window`` bounds the memory of which old seqs were seen (a late message
    older than the window is counted as a repeat: it is stale either way).
    """

    def __init__(self, window: int = 4096):
        if window < 1:
            raise ValueError(f"window: {window} must be >= 1")
        self.window = int(window)
        self.counts = LinkCounts()
        self._missing: set[int] = set()  # skipped seqs within the window, not received yet

    def receive(self, seq: int) -> str:
        """NEW, DUPLICATE, LATE or REPEAT for the message numbered ``seq`` (>= 1); counts it."""
        seq = int(seq)
        if seq < 1:
            raise ValueError(f"seq: {seq} must be >= 1 (the senders number from 1)")
        counts = self.counts
        counts.received += 1
        newest = counts.newest_seq
        if seq > newest:
            skipped = range(max(newest + 1, seq - self.window), seq)
            self._missing.update(skipped)
            counts.lost += seq - newest - 1
            counts.newest_seq = seq
            floor = seq - self.window
            if self._missing and min(self._missing) <= floor:
                self._missing = {s for s in self._missing if s > floor}
            counts.new += 1
            return NEW
        if seq == newest:
            counts.duplicate += 1
            return DUPLICATE
        if seq in self._missing:
            self._missing.discard(seq)
            counts.lost -= 1
            counts.late += 1
            return LATE
        counts.repeat += 1
        return REPEAT
