"""Group the messages of several inputs by their stamp (the lockstep key), ROS-free.

An ECU answers sample k only when it holds every input stamped t_k. Sets that can no longer
complete (the plant moved on after a timeout) are discarded as soon as a newer set completes.

An ``optional`` input (the ABS's stability-controller command: issue 21 item 3, a lost or frozen
controller) can be given up on: :meth:`StampJoin.expire` completes a set that holds every other
input without it, and the input is then *lost*: the next sets complete without waiting for it.
A lost input that sends again (any stamp, a late one too) is *back*: awaited again from the next
set on. Which sets to expire, and when, is the caller's (a wall-clock timeout: ``LockstepEcu``).
"""


class StampJoin:
    def __init__(self, names, max_pending: int = 64, optional=()):
        self.names = tuple(names)
        unknown = [n for n in optional if n not in self.names]
        if unknown:
            raise KeyError(f"optional input(s) {unknown} not among the inputs {self.names}")
        self.optional = frozenset(optional)
        self.max_pending = max_pending
        self._pending: dict = {}   # stamp -> {name: message}
        self.last = None           # stamp of the newest completed set
        self.dropped = 0           # messages for a finished stamp, duplicates, overflow
        self.lost: set = set()     # optional inputs given up on (not awaited until they send again)

    def offer(self, name, stamp, message):
        """Add one message; return the complete {name: message} set for ``stamp``, or None."""
        if name not in self.names:
            raise KeyError(f"unknown input {name!r}; expected one of {self.names}")
        self.lost.discard(name)    # it sends: awaited again (from this set on, if it is still open)
        if self.last is not None and stamp <= self.last:
            self.dropped += 1
            return None
        slot = self._pending.setdefault(stamp, {})
        if name in slot:
            self.dropped += 1
            return None
        slot[name] = message
        if self._complete(stamp):
            return slot
        while len(self._pending) > self.max_pending:
            self.dropped += len(self._pending.pop(min(self._pending)))
        return None

    def _complete(self, stamp) -> bool:
        """Whether the set of ``stamp`` holds every input not lost; if so it is taken (with every older set)."""
        slot = self._pending[stamp]
        if any(n not in slot and n not in self.lost for n in self.names):
            return False
        for s in [s for s in self._pending if s <= stamp]:
            del self._pending[s]
        self.last = stamp
        return True

    def waiting(self):
        """(stamp, missing names) of the oldest open set that lacks optional inputs only, else None."""
        for stamp in sorted(self._pending):
            missing = tuple(n for n in self.names if n not in self._pending[stamp])
            if missing and all(n in self.optional for n in missing):
                return stamp, missing
        return None

    def expire(self, stamp) -> list:
        """Give up on the optional inputs the set of ``stamp`` lacks (they become lost) and
        complete it; the [(stamp, set)] completed by that, oldest first (a newer open set may
        complete too, once those inputs are no longer awaited). KeyError for a set that is not
        open or lacks a required input."""
        slot = self._pending[stamp]
        missing = [n for n in self.names if n not in slot]
        required = [n for n in missing if n not in self.optional]
        if required:
            raise KeyError(f"the set of stamp {stamp} lacks required input(s) {required}")
        self.lost.update(missing)
        done = []
        for s in sorted(self._pending):
            if s >= stamp:
                held = self._pending[s]
                if self._complete(s):
                    done.append((s, held))
        return done
