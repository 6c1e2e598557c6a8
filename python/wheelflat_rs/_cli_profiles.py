"""The command line's wheel and rail profiles (``--wheel-profile``, ``--rail-profile``,
``--rail-inclination``, ``--lateral-shift``): the flat on them, and the line that reports
their contact point."""

from __future__ import annotations

import math
from typing import Any

from ._cli_units import CliError, parse_quantity


def _load(name: str, builtins: dict[str, Any], option: str) -> Any:
    from . import profiles as P

    if name in builtins:
        return builtins[name]()
    try:
        return P.Profile.from_file(name)
    except (OSError, ValueError) as e:
        raise CliError(f"invalid {option}: {e}") from None


def _no_placement(args) -> None:
    """Without profiles, the options that place the wheel on them are errors."""
    given = getattr(args, "given_options", frozenset())
    for option in ("--rail-inclination", "--lateral-shift"):
        if option in given:
            raise CliError(
                f"invalid {option}: it places the wheel on the rail profiles, given by "
                "--wheel-profile and --rail-profile"
            )


def profile_pair(args, wheel_radius: float) -> Any:
    """The profiles of the command line on a wheel of ``wheel_radius`` (m), or None."""
    wheel, rail = getattr(args, "wheel_profile", None), getattr(args, "rail_profile", None)
    if wheel is None and rail is None:
        _no_placement(args)
        return None
    if wheel is None or rail is None:
        raise CliError("invalid --wheel-profile / --rail-profile: give both")
    from . import profiles as P

    w = _load(wheel, {"s1002": P.s1002, "cylinder": P.cylinder, "cone": P.cone}, "--wheel-profile")
    r = _load(rail, {"60e1": P.rail_60e1, "crowned": P.crowned_rail}, "--rail-profile")
    incl = getattr(args, "rail_inclination", "1:40")
    text = getattr(args, "lateral_shift", "0")
    shift = parse_quantity(text, "length", "mm", "--lateral-shift")
    if not math.isfinite(shift):
        raise CliError(f"invalid --lateral-shift: got {text!r}, expected a finite length")
    try:
        return P.ProfilePair(
            w,
            r,
            inclination=None if incl == "none" else incl,
            lateral_shift=shift,
            wheel_radius=wheel_radius,
        )
    except ValueError as e:
        raise CliError(f"invalid profiles: {e}") from None


def on_profiles(args, flat: Any, wheel_radius: float | None) -> tuple[Any, Any]:
    """``(flat on the command line's profiles, their pair)``, or ``(flat, None)`` without
    profiles; a round wheel (``flat`` None) of ``wheel_radius`` (m, None: 0.5) gets the pair
    alone. Prints the contact point and its local geometry."""
    if getattr(args, "wheel_profile", None) is None and getattr(args, "rail_profile", None) is None:
        _no_placement(args)
        return flat, None
    if flat is None:
        pair = profile_pair(args, 0.5 if wheel_radius is None else wheel_radius)
        on = None
    else:
        pair = profile_pair(args, flat.wheel_radius)
        try:
            on = pair.with_flat(flat)
        except ValueError as e:
            raise CliError(f"invalid profiles: {e}") from None
    rep = pair.report()
    try:
        k = f"{pair.k_hertz():.4g} N/m^1.5"
    except ValueError:
        k = "none (a conformal contact point)"
    print(
        f"profiles {pair.wheel.name} on {pair.rail.name}: contact at y = "
        f"{rep['contact_y'] * 1e3:.2f} mm, rolling radius {rep['rolling_radius'] * 1e3:.1f} mm,"
        f" R_x {rep['R_x'] * 1e3:.1f} mm, R_y {rep['R_y'] * 1e3:.1f} mm, K_H {k}"
    )
    return on, pair
