"""Group the messages of several inputs by their stamp (the lockstep key), ROS-free.

An ECU answers sample k only when it holds every input stamped t_k. Sets that can no longer
complete (the plant moved on after a timeout) are discarded as soon as a newer set completes.
"""


class StampJoin:
    def __init__(self, names, max_pending: int = 64):
        self.names = tuple(names)
        self.max_pending = max_pending
        self._pending: dict = {}   # stamp -> {name: message}
        self.last = None           # stamp of the newest completed set
        self.dropped = 0           # messages for a finished stamp, duplicates, overflow

    def offer(self, name, stamp, message):
        """Add one message; return the complete {name: message} set for ``stamp``, or None."""
        if name not in self.names:
            raise KeyError(f"unknown input {name!r}; expected one of {self.names}")
        if self.last is not None and stamp <= self.last:
            self.dropped += 1
            return None
        slot = self._pending.setdefault(stamp, {})
        if name in slot:
            self.dropped += 1
            return None
        slot[name] = message
        if len(slot) == len(self.names):
            for s in [s for s in self._pending if s <= stamp]:
                del self._pending[s]
            self.last = stamp
            return slot
        while len(self._pending) > self.max_pending:
            self.dropped += len(self._pending.pop(min(self._pending)))
        return None
