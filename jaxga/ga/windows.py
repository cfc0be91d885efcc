"""A point's start against its windows, and the candidate start shifts of the ``no_wait``
and ``flexible`` schedules (docs/model.md, "Timing of a route"); :mod:`jaxga.ga.routes` grows
and closes routes with them.

Along a tour, let ``offset_k`` be the no-wait arrival at position k after a take-off at 0
from position 0. Every start of any route over the tour is then ``offset_k + d`` for a shift
``d`` that is shared by the points of a block without waiting: a point's penalty at a shift
``d`` does not depend on where its route began. The candidate shifts are the kinks
``bound - offset_k`` of every window bound of every point, and each route start's own "take
off at 0" shift; the set is shared by the whole tour (:func:`candidates`) and each point is
evaluated on it once (:func:`at_candidates`).

- ``no_wait``: one shift per route (the take-off); least excess outside tolerance, then
  least penalty, then earliest (:class:`TakeoffScan`).
- ``flexible``: shifts non-decreasing along the route (waiting allowed, never starting
  before arrival): a dynamic program of prefix minima over the candidates (each point's
  least penalty so far at the shifts up to each candidate, :class:`StartScan`), exact as in
  the oracle.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import jax
import jax.numpy as jnp

from .instance import Instance

if TYPE_CHECKING:
    from .routes import Stop

# float32 slack: seconds for starts against window bounds, and the share of a route's
# penalty within which schedules count as equally good (a sum of L float32 penalties carries
# a few L ulps of rounding; and a start rounded by TIME_TOL seconds moves a penalty by up to
# TIME_TOL times a penalty rate).
TIME_TOL = 1e-3
PENALTY_RTOL = 1e-5


def window_penalty(start, stop: Stop, inst: Instance):
    """Formula (5) at ``start``, yuan."""
    p = inst.params
    return (p.early_per_s * jnp.maximum(stop.window_start - start, 0.0)
            + p.late_per_s * jnp.maximum(start - stop.window_end, 0.0))


def outside(start, stop: Stop):
    """(raw seconds outside the tolerance window, whether beyond the tolerance slack)."""
    below = stop.tolerance_start - start
    above = start - stop.tolerance_end
    return jnp.maximum(below, 0.0) + jnp.maximum(above, 0.0), (below > TIME_TOL) | (above > TIME_TOL)


class Candidates(NamedTuple):
    """The candidate shifts of a tour, shape (C,) each, C = 5n, in no particular order."""

    shift: jax.Array    # candidate shift d, seconds
    owner: jax.Array    # int32 tour position whose window bound made it (-1: a take-off shift)
    bound: jax.Array    # that bound: the owner's start at this shift, exactly


def candidates(stops: Stop, offsets, policy: str, ready=0.0) -> Candidates | None:
    """The tour's candidate shifts (None under ``wait``): ``bound - offset_k`` for the four
    window bounds of each position k, and ``takeoff_k - offset_k + ready``, the shift at
    which a route starting at position k takes off at ``ready`` (its UAV's earliest), at
    index ``4 n + k``."""
    if policy == "wait":
        return None
    n = offsets.shape[0]
    bounds = jnp.stack([stops.tolerance_start, stops.window_start, stops.window_end,
                        stops.tolerance_end])
    shift = jnp.concatenate([(bounds - offsets).ravel(), stops.takeoff - offsets + ready])
    owner = jnp.concatenate([jnp.tile(jnp.arange(n), 4), jnp.full(n, -1)]).astype(jnp.int32)
    bound = jnp.concatenate([bounds.ravel(), jnp.zeros(n, bounds.dtype)])
    return Candidates(shift, owner, bound)


class PointAtCandidates(NamedTuple):
    """One point's criteria at every candidate shift, shape (C,) each, and the rounding
    slack of the instance's penalty rates."""

    excess: jax.Array   # raw seconds outside its tolerance window
    flagged: jax.Array  # those seconds where beyond the slack, else 0
    count: jax.Array    # 1 where beyond the slack
    penalty: jax.Array  # window penalty, yuan
    inside: jax.Array   # bool: within the tolerance window (with slack)
    slack: jax.Array    # () yuan a start rounded by TIME_TOL seconds may move a penalty by


def at_candidates(cands: Candidates, stop: Stop, offset, position, inst: Instance
                  ) -> PointAtCandidates:
    """The point at tour ``position`` (no-wait arrival ``offset``) at every candidate shift.

    At the shifts its own window bounds made, it starts exactly on the bound: the float32
    sum ``(bound - offset) + offset`` may miss it by a rounding, which would break the ties
    between equally good schedules that the earliest-schedule rules rely on.
    """
    start = jnp.where(cands.owner == position, cands.bound, cands.shift + offset)
    raw, flag = outside(start, stop)
    p = inst.params
    return PointAtCandidates(excess=raw, flagged=jnp.where(flag, raw, 0.0),
                             count=flag.astype(jnp.float32),
                             penalty=window_penalty(start, stop, inst), inside=~flag,
                             slack=TIME_TOL * jnp.maximum(p.early_per_s, p.late_per_s))


class TakeoffScan(NamedTuple):
    """``no_wait``: one route's criteria summed over its points at every candidate shift."""

    excess: jax.Array   # (C,) seconds outside tolerance windows; inf where taking off early
    penalty: jax.Array  # (C,) window penalty, yuan
    count: jax.Array    # (C,) starts outside tolerance (beyond TIME_TOL)
    flagged: jax.Array  # (C,) seconds outside tolerance of those starts
    takeoff: jax.Array  # () the shift at which it takes off at its earliest


class StartScan(NamedTuple):
    """``flexible``: the dynamic program of one route over the candidate shifts, and what
    its schedule reads of it (:func:`last_shift`), kept as it grows so that a route is
    priced without another pass over the candidates."""

    best: jax.Array      # (C,) least penalty of its points so far with the last shift <= d
    earliest: jax.Array  # () least, over its points so far, of each one's earliest best shift
    takeoff: jax.Array   # () the shift at which it takes off at its earliest
    least: jax.Array     # () yuan, least penalty of its points so far (best's minimum; an
    #                      empty route: 0, inf where no shift is valid)
    last: jax.Array      # () seconds, the earliest shift whose best is within the tolerance
    #                      of ``least`` (an empty route: its earliest valid shift)


def open_scan(cands: Candidates | None, takeoff_shift, policy: str, airborne=False):
    """The empty scan of a route that takes off at its earliest (its UAV's ready time, 0 on
    the ground at the day's start) at the shift ``takeoff_shift``. Under ``no_wait`` a UAV
    in flight (``airborne``, may be traced) flies on at once: that shift alone."""
    if cands is None:
        return None
    valid = cands.shift >= takeoff_shift
    if policy == "no_wait" and airborne is not False:
        valid = jnp.where(airborne, cands.shift == takeoff_shift, valid)
    takeoff = jnp.asarray(takeoff_shift, cands.shift.dtype)
    if policy == "flexible":
        any_valid = valid.any()
        return StartScan(best=jnp.where(valid, 0.0, jnp.inf),
                         earliest=jnp.full((), jnp.inf, cands.shift.dtype), takeoff=takeoff,
                         least=jnp.where(any_valid, 0.0, jnp.inf),
                         last=jnp.where(valid | ~any_valid, cands.shift, jnp.inf).min())
    zero = jnp.zeros_like(cands.shift)
    return TakeoffScan(excess=jnp.where(valid, 0.0, jnp.inf), penalty=zero, count=zero,
                       flagged=zero, takeoff=takeoff)


def _prefix_minima(value, shift):
    """For each candidate, the least ``value`` (C,) over the candidates of shift at most its
    own; the least value; and the least shift attaining it.

    ``value`` is a convex function of the shift (a route's least penalty so far plus a
    point's convex window penalty, infinite outside an interval), so it falls to its least
    value and rises after it: the minima are the values themselves up to the earliest
    arg-min and that minimum after it. So the candidates need no sorting, and two reductions
    replace a sequential scan over them. (Candidates of equal shift have equal values up to
    a rounding, which is all that may tell which of them counts.)
    """
    least = value.min()
    earliest = jnp.where(value == least, shift, jnp.inf).min()
    return jnp.where(shift <= earliest, value, least), least, earliest


def accumulate_start(scan: StartScan, point: PointAtCandidates, cands: Candidates):
    """``flexible``: the route's scan with the point added, and the point's own earliest best
    shift (the shift at which the earliest optimal schedule starts it, if no later point
    needs it earlier)."""
    value = jnp.where(point.inside, point.penalty, jnp.inf) + scan.best
    best, least, earliest = _prefix_minima(value, cands.shift)
    # The earliest shift whose best is within the slack of the least: best is value up to
    # ``earliest`` and the least after it, so that shift is the earliest of value's own.
    slack = jnp.maximum(PENALTY_RTOL * jnp.maximum(1.0, jnp.abs(least)), point.slack)
    last = jnp.where(value <= least + slack, cands.shift, jnp.inf).min()
    return StartScan(best=best, earliest=jnp.minimum(scan.earliest, earliest),
                     takeoff=scan.takeoff, least=least, last=last), earliest


def accumulate(scan, point: PointAtCandidates, cands: Candidates | None):
    """Add a point (evaluated by :func:`at_candidates`) to a route's scan (None: ``wait``)."""
    if scan is None:
        return None
    if isinstance(scan, StartScan):
        return accumulate_start(scan, point, cands)[0]
    return TakeoffScan(excess=scan.excess + point.excess, penalty=scan.penalty + point.penalty,
                       count=scan.count + point.count, flagged=scan.flagged + point.flagged,
                       takeoff=scan.takeoff)


def last_shift(scan: StartScan):
    """``flexible``: (the route's least penalty, the shift of its last start in the earliest
    optimal schedule: the earliest candidate whose penalty is within the tolerance of the
    least, the larger of ``PENALTY_RTOL`` times max(1, the least) and a start's ``TIME_TOL``
    at the dearer rate, yuan). The schedule backwards: the last start at that shift, each
    earlier one at the least of its own earliest best shift (:func:`accumulate_start`) and
    the next one's (the values are convex)."""
    return scan.least, scan.last
