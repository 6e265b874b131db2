"""Per-variant settings of a configuration dataclass (one variant's own weights, bounds
and gains over the shared ones).

``variant_settings_class(MpcParams, "MpcVariantSettings")`` is a dataclass with every
field of ``MpcParams`` typed ``T | None`` and defaulting to None ("not set"), so that
Drake's typed YAML loader reads a partial mapping such as ``{w_theta: [25, 25, 1000]}``
(one entry of ``mpc.variants``) into it; :func:`apply_variant_settings` lays its set
fields over a full configuration.
"""

from __future__ import annotations

import dataclasses
import typing


def variant_settings_class(cls: type, name: str, *, exclude: tuple[str, ...] = ()) -> type:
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
    out.__doc__ = (f"One variant's settings, a partial {cls.__name__}: each field set (not "
                   f"None) replaces the shared value.")
    return out


def set_fields(settings) -> dict:
    """The fields of a variant's settings that are set (not None)."""
    return {f.name: getattr(settings, f.name) for f in dataclasses.fields(settings)
            if getattr(settings, f.name) is not None}


def apply_variant_settings(config, settings, **changes):
    """``config`` with the set fields of ``settings`` (then ``changes``) replaced; lists
    are copied, so the result shares no mutable value with the settings."""
    values = {k: list(v) if isinstance(v, list) else v for k, v in set_fields(settings).items()}
    values.update(changes)
    return dataclasses.replace(config, **values)


def validate_variant_settings(config, params_cls: type, variants: typing.Sequence[str]
                              ) -> None:
    """Check ``config.variants``: every key a known variant and every resolved
    configuration valid by ``params_cls.validate``.

    Raises:
        ValueError: naming the variant's settings, ``variants.mit.w_p ...`` or
            ``variants.cheetah: unknown variant (known: ...)``.
    """
    for name in config.variants:
        if name not in variants:
            raise ValueError(f"variants.{name}: unknown variant (known: "
                             f"{', '.join(variants)})")
        try:
            params_cls.validate(config.resolved(name))
        except ValueError as err:
            raise ValueError(f"variants.{name}.{err}") from err
