"""Keyboard bindings (teleop_twist_keyboard's) and the command they produce, ROS-free.

::

    u  i  o        forward-left   forward   forward-right
    j  k  l        turn left      stop      turn right
    m  ,  .        back-left(*)   back      back-right(*)

    q/z  speed and turn x1.1 / x0.9      w/x  speed only      e/c  turn only
    k or space: stop        Ctrl-C: zero Twist, close the bag, quit

(*) as in teleop_twist_keyboard, ``m`` and ``.`` reverse with the turn sign of ``o`` and
``u`` flipped: ``m`` = (-1, -1), ``.`` = (-1, +1) in (linear, angular) units.

A terminal reports key presses, not releases: :class:`KeyCommand` holds the last motion key
for ``key_timeout`` seconds (long enough to bridge the terminal's auto-repeat delay) and
then stops.  Velocities are limited to what the robot can do: |v| <= 0.5 m/s and
|w| <= 30 deg per 0.3 s step (1.745 rad/s), the simulator's limits.
"""

from __future__ import annotations

from dataclasses import dataclass

from fuzzy_avoid.core.constants import TIME_STEP, Y2_MAX

#: Largest speed the scale keys may reach (the simulator's MAX_SPEED), m/s.
MAX_SPEED = 0.5
#: Largest turn rate the scale keys may reach: 30 deg per decision step, rad/s.
MAX_TURN = Y2_MAX / TIME_STEP

#: key -> (linear sign, angular sign)
MOVE_BINDINGS: dict[str, tuple[int, int]] = {
    "u": (1, 1),
    "i": (1, 0),
    "o": (1, -1),
    "j": (0, 1),
    "l": (0, -1),
    "m": (-1, -1),
    ",": (-1, 0),
    ".": (-1, 1),
}
#: key -> (speed factor, turn factor)
SPEED_BINDINGS: dict[str, tuple[float, float]] = {
    "q": (1.1, 1.1),
    "z": (0.9, 0.9),
    "w": (1.1, 1.0),
    "x": (0.9, 1.0),
    "e": (1.0, 1.1),
    "c": (1.0, 0.9),
}
STOP_KEYS = frozenset({"k", " "})

HELP_LINES: tuple[str, ...] = (  # at most 28 characters: they fit beside the view
    "u i o  fwd-left/fwd/fwd-rt",
    "j k l  left / STOP / right",
    "m , .  back-l/back/back-rt",
    "q/z both w/x speed e/c turn",
    "k,space stop  Ctrl-C quit",
)


@dataclass
class KeyCommand:
    """The operator's current command, driven by key presses and the clock.

    ``speed`` (m/s) and ``turn`` (rad/s) are the magnitudes the scale keys adjust; the
    motion key sets the signs.  All times are seconds on one monotonic clock.
    """

    speed: float
    turn: float
    key_timeout: float
    linear_sign: int = 0
    angular_sign: int = 0
    last_motion_key: float | None = None
    last_key: str = ""

    def __post_init__(self) -> None:
        self.speed = min(abs(self.speed), MAX_SPEED)
        self.turn = min(abs(self.turn), MAX_TURN)

    def press(self, key: str, now: float) -> bool:
        """Apply one key; returns True when it was a binding (else it is ignored)."""
        if key in MOVE_BINDINGS:
            self.linear_sign, self.angular_sign = MOVE_BINDINGS[key]
            self.last_motion_key = now
        elif key in SPEED_BINDINGS:
            fs, ft = SPEED_BINDINGS[key]
            self.speed = min(self.speed * fs, MAX_SPEED)
            self.turn = min(self.turn * ft, MAX_TURN)
        elif key in STOP_KEYS:
            self.stop()
        else:
            return False
        self.last_key = key
        return True

    def stop(self) -> None:
        self.linear_sign = self.angular_sign = 0
        self.last_motion_key = None

    def update(self, now: float) -> None:
        """Stop when no motion key came for ``key_timeout`` seconds."""
        if self.last_motion_key is not None and now - self.last_motion_key > self.key_timeout:
            self.stop()

    @property
    def moving(self) -> bool:
        return self.linear_sign != 0 or self.angular_sign != 0

    def twist(self) -> tuple[float, float]:
        """(linear.x m/s, angular.z rad/s) to publish now."""
        return self.linear_sign * self.speed, self.angular_sign * self.turn


def decode_keys(data: bytes) -> list[str]:
    """Split raw terminal input into keys; escape sequences (arrows...) are dropped whole."""
    keys: list[str] = []
    text = data.decode("utf-8", "replace")
    i = 0
    while i < len(text):
        ch = text[i]
        if ch == "\x1b":
            # ESC [ ... final byte in @..~, or ESC O x (SS3), or a lone ESC.
            j = i + 1
            if j < len(text) and text[j] in "[O":
                j += 1
                while j < len(text) and not ("@" <= text[j] <= "~"):
                    j += 1
                j += 1
            i = j
            continue
        keys.append(ch)
        i += 1
    return keys
