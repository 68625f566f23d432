"""Communication delays: the model as data (issue 26).

:class:`Delay` states a delay and where it acts (docs/guide/delays.md states the claims):

* ``structure="relative"`` (Olfati-Saber and Murray, IEEE TAC 49 (2004)): agent ``i`` uses the
  delayed relative state, ``u_i = sum_j a_ij (x_j(t - tau) - x_i(t - tau))``, so a CT mode is
  ``x'(t) = -L_s x(t - tau)`` and a DT mode ``x(k+1) = x(k) - h L_s x(k - d)``;
* ``structure="neighbours"``: only the neighbours' states are delayed,
  ``u_i = sum_j a_ij (x_j(t - tau) - x_i(t))``, so a CT mode is
  ``x'(t) = -D_s x(t) + A_s x(t - tau)`` (``D_s`` the in-degrees, ``A_s`` the adjacency).

``tau >= 0`` is the CT delay in time units (exact rational), ``d >= 0`` the DT delay in steps;
``ct=False`` means DT-only switching (as in the dwell model), so ``tau`` does not apply. By
default ``ct`` follows what is stated: a delay with ``tau`` has CT modes (CT switching with the
delay ``tau``), a delay with ``d`` alone is DT-only switching (``x(k+1) = x(k) - h L_s x(k - d)``
between the graphs); ``ct=True`` with a DT delay asks for mixed CT/DT switching with delays,
which lmicons does not cover (no sound model of the history across CT segments is stated), and
the answer says so.
:func:`as_delay` reads what the API accepts and :func:`parse_delay` the CLI forms
``d=2``, ``tau=0.1`` and ``tau=0.1,structure=neighbours``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from ..errors import ArgumentError
from ..proofs.exact import fraction_str, to_level

__all__ = ["Delay", "STRUCTURES", "as_delay", "parse_delay"]

#: The delay structures (see the module docstring).
STRUCTURES = ("relative", "neighbours")

_KEYS = ("d", "tau", "structure", "ct")


def _read_d(d: Any) -> int | None:
    if d is None:
        return None
    ok = False
    if not isinstance(d, bool):
        try:
            ok = int(d) == d and int(d) >= 0
        except (TypeError, ValueError):
            ok = False
    if not ok:
        raise ArgumentError(f"delay d must be an integer >= 0 (DT steps), got {d!r}")
    return int(d)


@dataclass(frozen=True)
class Delay:
    """A communication delay: ``d`` DT steps and/or ``tau`` CT time units, and its structure.

    Parameters
    ----------
    d : int or None
        DT delay in steps (``>= 0``); None: no DT delay stated.
    tau : rational-like or None
        CT delay in time units, read exactly (``0.1`` is 1/10; ``>= 0``); None: no CT delay
        stated.
    structure : {"relative", "neighbours"}
        Which states are delayed (see the module docstring).
    ct : bool, optional
        Whether CT modes are part of the signals (False: DT-only switching; then ``tau`` must
        be None). Default: True when ``tau`` is given, False otherwise.

    Raises
    ------
    ArgumentError
        Neither ``d`` nor ``tau`` given, ``d`` not an integer ``>= 0``, ``tau`` negative or
        not a number, an unknown structure, ``ct`` not a bool, or ``tau`` with ``ct=False``.

    Examples
    --------
    >>> Delay(tau="0.1")
    Delay(d=None, tau=Fraction(1, 10), structure='relative', ct=True)
    >>> Delay(d=2).ct, Delay(d=2, tau=0).ct
    (False, True)
    >>> str(Delay(tau="1/10", structure="neighbours")), str(Delay(d=2, ct=False))
    ('CT delay tau = 1/10 (neighbours)', 'DT delay d = 2 (relative), DT only')
    >>> Delay.from_dict(Delay(d=1, tau=0.5).to_dict()) == Delay(d=1, tau=0.5)
    True
    >>> Delay(tau=-1)
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: delay tau must be >= 0, got -1
    """

    d: int | None = None
    tau: Fraction | None = None
    structure: str = "relative"
    ct: bool | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "d", _read_d(self.d))
        if self.tau is not None:
            object.__setattr__(self, "tau", to_level(self.tau, "delay tau", positive=False))
        if self.ct is None:
            object.__setattr__(self, "ct", self.tau is not None)
        if self.structure not in STRUCTURES:
            raise ArgumentError(f"delay structure must be one of {', '.join(STRUCTURES)}, got "
                                f"{self.structure!r}")
        if not isinstance(self.ct, bool):
            raise ArgumentError(f"delay ct must be True or False, got {self.ct!r}")
        if self.d is None and self.tau is None:
            raise ArgumentError("a delay needs d (DT steps) or tau (CT time units)")
        if self.tau is not None and not self.ct:
            raise ArgumentError("delay tau is the CT delay: it does not go with ct=False "
                                "(DT-only switching)")

    def to_dict(self) -> dict[str, Any]:
        """``{"d": int | None, "tau": "p/q" | None, "structure": str, "ct": bool}`` (the file
        layout)."""
        return {"d": self.d, "tau": None if self.tau is None else fraction_str(self.tau),
                "structure": self.structure, "ct": self.ct}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "delay") -> Delay:
        """Read :meth:`to_dict`'s layout (the message of a bad entry names ``source``)."""
        return as_delay(data, source=source)

    def __str__(self) -> str:
        parts = []
        if self.tau is not None:
            parts.append(f"CT delay tau = {fraction_str(self.tau)}")
        if self.d is not None:
            parts.append(f"DT delay d = {self.d}")
        text = ", ".join(parts) + f" ({self.structure})"
        return text + ("" if self.ct else ", DT only")


def _read_ct(value: Any, source: str) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip().lower() in ("true", "false"):
        return value.strip().lower() == "true"
    raise ArgumentError(f"{source}: ct must be true or false, got {value!r}")


def parse_delay(text: str, *, source: str = "--delay") -> Delay:
    """A :class:`Delay` from the CLI form ``key=value[,key=value...]``: keys ``d``, ``tau``,
    ``structure`` (``relative`` | ``neighbours``) and ``ct`` (``true`` | ``false``).

    Raises
    ------
    ArgumentError
        An entry that is not ``key=value``, an unknown or repeated key, or a bad value; the
        message names ``source``.

    Examples
    --------
    >>> parse_delay("d=2")
    Delay(d=2, tau=None, structure='relative', ct=False)
    >>> parse_delay("tau=0.1,structure=neighbours").tau
    Fraction(1, 10)
    >>> parse_delay("tau=0.1,dd=2")
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: --delay: unknown key 'dd' (expected d, tau, structure, ct)
    """
    if not isinstance(text, str):
        raise ArgumentError(f"{source}: expected text such as 'tau=0.1', got {text!r}")
    entries: dict[str, str] = {}
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        key, sep, value = part.partition("=")
        key = key.strip()
        if not sep or not key or not value.strip():
            raise ArgumentError(f"{source}: expected key=value (d=2, tau=0.1, "
                                f"structure=neighbours), got {part!r}")
        if key not in _KEYS:
            raise ArgumentError(f"{source}: unknown key {key!r} (expected {', '.join(_KEYS)})")
        if key in entries:
            raise ArgumentError(f"{source}: {key} given twice")
        entries[key] = value.strip()
    if not entries:
        raise ArgumentError(f"{source}: expected d=STEPS or tau=TIME, got {text!r}")
    data: dict[str, Any] = dict(entries)
    if "ct" in data:
        data["ct"] = _read_ct(data["ct"], source)
    if "d" in data:
        try:
            data["d"] = int(data["d"])
        except ValueError:
            raise ArgumentError(f"{source}: d must be an integer >= 0 (DT steps), got "
                                f"{entries['d']!r}") from None
    return as_delay(data, source=source)


def as_delay(value: Any, *, source: str = "delay") -> Delay:
    """A :class:`Delay` from a Delay, a mapping with the keys of :meth:`Delay.to_dict`, or the
    CLI text of :func:`parse_delay`.

    Raises
    ------
    ArgumentError
        Anything else, or out-of-range values (the message names ``source``).

    Examples
    --------
    >>> as_delay({"tau": "1/5", "structure": "neighbours"}).structure
    'neighbours'
    >>> as_delay(3)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    lmicons.errors.ArgumentError: delay: expected a Delay, a mapping with d, tau, ... got 3
    """
    if isinstance(value, Delay):
        return value
    if isinstance(value, str):
        return parse_delay(value, source=source)
    if isinstance(value, Mapping):
        unknown = sorted(str(k) for k in value if k not in _KEYS)
        if unknown:
            raise ArgumentError(f"{source}: unknown key(s) {', '.join(unknown)} (expected "
                                f"{', '.join(_KEYS)})")
        try:
            ct = value.get("ct")
            return Delay(d=value.get("d"), tau=value.get("tau"),
                         structure=value.get("structure", "relative"),
                         ct=ct if ct is None or isinstance(ct, bool) else _read_ct(ct, source))
        except ArgumentError as exc:
            msg = str(exc)
            raise ArgumentError(msg if msg.startswith(source) else f"{source}: {msg}") from None
    raise ArgumentError(f"{source}: expected a Delay, a mapping with {', '.join(_KEYS)} or "
                        f"text such as 'tau=0.1', got {value!r}")
