"""Partial overlays of a configuration dataclass (per-variant weights, bounds and gains).

``overlay_class(MpcParams, "MpcOverlay")`` is a dataclass with every field of
``MpcParams`` typed ``T | None`` and defaulting to None ("not set"), so that Drake's typed
YAML loader reads a partial mapping such as ``{w_theta: [25, 25, 1000]}`` into it;
:func:`apply_overlay` lays its set fields over a full configuration.
"""

from __future__ import annotations

import dataclasses
import typing


def overlay_class(cls: type, name: str, *, exclude: tuple[str, ...] = ()) -> type:
    """A dataclass of ``cls``'s fields (but ``exclude``), each ``T | None = None``.

    The class is created in ``cls``'s module under ``name``: assign it there to that name
    (it must be found there to be pickled, e.g. by a process pool).
    """
    hints = typing.get_type_hints(cls)
    fields = []
    for f in dataclasses.fields(cls):
        if f.name in exclude:
            continue
        hint = hints[f.name]
        if type(None) not in typing.get_args(hint):
            hint = hint | None
        fields.append((f.name, hint, dataclasses.field(default=None)))
    out = dataclasses.make_dataclass(name, fields)
    out.__module__ = cls.__module__
    out.__doc__ = (f"A partial {cls.__name__}: each field set (not None) replaces the "
                   f"shared value.")
    return out


def set_fields(overlay) -> dict:
    """The fields of an overlay that are set (not None)."""
    return {f.name: getattr(overlay, f.name) for f in dataclasses.fields(overlay)
            if getattr(overlay, f.name) is not None}


def apply_overlay(config, overlay, **changes):
    """``config`` with the set fields of ``overlay`` (then ``changes``) replaced; lists are
    copied, so the result shares no mutable value with the overlay."""
    values = {k: list(v) if isinstance(v, list) else v for k, v in set_fields(overlay).items()}
    values.update(changes)
    return dataclasses.replace(config, **values)


def validate_overlays(config, params_cls: type, variants: typing.Sequence[str]) -> None:
    """Check ``config.variants``: every key a known variant and every resolved
    configuration valid by ``params_cls.validate``.

    Raises:
        ValueError: naming the overlay, ``variants.mit.w_p ...`` or ``variants.cheetah:
            unknown variant (known: ...)``.
    """
    for name in config.variants:
        if name not in variants:
            raise ValueError(f"variants.{name}: unknown variant (known: "
                             f"{', '.join(variants)})")
        try:
            params_cls.validate(config.resolved(name))
        except ValueError as err:
            raise ValueError(f"variants.{name}.{err}") from err
