"""
What the middleware tells a subscriber about delivery: queued messages and sequence gaps.

- :func:`take_queued` takes the next message already queued on a subscription, with its
  message info, without waiting.  rclpy (Jazzy) has no public call for this, so it is the one
  place that uses the subscription handle's ``take_message``;
  ``test_hostile.py::test_take_queued_matches_this_rclpy`` fails when rclpy changes it.
- :class:`SequenceGaps` counts the messages a publisher sent that never arrived, from the
  ``publication_sequence_number`` of the message info (1, 2, 3, ... per publisher; a jump
  from n to n + k means k - 1 messages were lost on the way, e.g. in a keep-last queue that
  overflowed in a burst).  Jazzy's message info carries no publisher identity, so the
  messages of several publishers are told apart by continuity: a number continues the
  sequence whose next expected number is the closest at or below it, and a number below every
  expected one starts a new sequence (a new or restarted publisher).  With one publisher, the
  usual case, the count is exact.
"""

from __future__ import annotations

from typing import Any, Mapping, Optional

# Sequences kept beyond the publisher count (publishers that left or restarted).
SPARE_SEQUENCES = 4


def take_queued(subscription: Any) -> Optional[tuple[Any, Mapping[str, Any]]]:
    """
    Take the next queued message of a subscription without waiting.

    Parameters
    ----------
    subscription : rclpy.subscription.Subscription
        A subscription of a node (not raw).

    Returns
    -------
    tuple of (message, dict) or None
        The message and its message info (``publication_sequence_number``,
        ``source_timestamp``, ...), or None when nothing is queued.

    """
    with subscription.handle:
        taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
    if taken is None:
        return None
    return taken[0], taken[1]


class SequenceGaps:
    """
    Count messages lost between publishers and this subscriber (see the module docstring).

    Attributes
    ----------
    lost : int
        Messages lost so far.

    """

    def __init__(self) -> None:
        self.lost = 0
        self._expected: list[int] = []

    def observe(self, info: Mapping[str, Any], publishers: int = 1) -> int:
        """
        Take one message's info; return how many messages were lost just before it.

        Parameters
        ----------
        info : mapping
            The message info of rclpy; without a positive ``publication_sequence_number``
            (middlewares that do not report it) nothing is counted.
        publishers : int
            The subscription's publisher count, bounding the sequences kept.

        Returns
        -------
        int
            The gap before this message (0 when none).

        """
        number = info.get('publication_sequence_number')
        expected = self._expected
        if expected and number == expected[0]:
            expected[0] = number + 1  # the usual case: the next of the latest sequence
            return 0
        if not isinstance(number, int) or number <= 0 or number >= 2 ** 63:
            return 0
        below = [k for k, expected in enumerate(self._expected) if expected <= number]
        if not below:
            self._expected.insert(0, number + 1)
            del self._expected[max(publishers, 1) + SPARE_SEQUENCES:]
            return 0
        index = max(below, key=lambda k: self._expected[k])
        gap = number - self._expected[index]
        del self._expected[index]
        self._expected.insert(0, number + 1)
        self.lost += gap
        return gap
